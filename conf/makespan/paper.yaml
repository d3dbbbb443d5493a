# Makespan model (stage `makespan`, package preempt.makespan).
# The paper's discrete-time chain spends one step per visit of Run (the "1 +" of Eq. 1
# and Eq. 9); 0 gives the continuous-time (jump process) form.
step_s: 1.0
seed: 0
# Apply the paper's validity rule (MTN >= MTF: TN costs MTF; MTN >= MTS: FN restarts
# averted). false: evaluate Eq. 1's chain everywhere (TN, FN always abort after MTN), the
# reading under which P_FN counts only attempts classified negative before they ended.
apply_validity: true
# Monte Carlo check of the closed forms at the operating point.
simulate_episodes: 200000
# PLACEHOLDER ASSUMPTION, replaced by the detect stage (pass its JSON with
# --operating-point). Only mtn_s = 36.26 s is printed in the paper; the predictor's
# conditional rates given the true outcome are ASSUMED here, not measured.
predictor_placeholder:
  source: assumed placeholder, replaced by the detect stage
  mtn_s: 36.26
  pos_given_success: 0.6   # P(Pos | success): TP
  neg_given_success: 0.1   # P(Neg | success): FN  (rest: NCS)
  neg_given_failure: 0.5   # P(Neg | failure): TN
  pos_given_failure: 0.1   # P(Pos | failure): FP  (rest: NCF)
sweep:
  points: 101          # grid points per swept parameter (plus the experimental value)
  time_factor: 3.0     # times sweep from value / factor to value * factor
  parameters: [p_fail, pos_given_success, neg_given_success, neg_given_failure,
               pos_given_failure, mtn_s, mtf_s, mts_s]
