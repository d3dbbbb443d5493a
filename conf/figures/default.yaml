# Paper figures (stages fig*; `preempt figure NAME`). One colour per policy in every
# figure, from the Okabe-Ito colour-blind-safe palette (Okabe & Ito 2008).
dpi: 200                    # PNG resolution
formats: [png, pdf]         # every figure is written in each of these (png, pdf, svg)
font_size: 8                # base font size (pt) at print width; titles +1, ticks -1 (>= 7)
palette:
  reactive: "#E69F00"       # orange
  preemptive: "#0072B2"     # blue
  oracle: "#009E73"         # bluish green
  ours: "#CC79A7"           # reddish purple
  neutral: "#999999"        # grey: reference lines, unclassified
# Markov-chain path styles (Fig. 2/3 captions): success green long-dashed (MTS), failure
# red short-dashed (MTF), negative classification orange dot-dash (MTN).
edges:
  success: "#009E73"
  failure: "#D55E00"
  negative: "#E69F00"
  catastrophic: "#000000"
# Outcome colours of attempts in the timeline (Fig. 2C).
outcomes:
  success: "#009E73"
  failure: "#D55E00"
  preempted: "#56B4E9"
# Fig. 5D: histogram bin width (s).
histogram_bin_s: 20
