"""The columnar store written by stage `preprocess` and read by every later stage.

On disk (`data/store/`): `attempts.parquet`, one row per attempt, and
`samples.parquet`, the F/T samples of all attempts, contiguous per attempt, in
`attempt_id` then time order. In memory: a `Store`, whose arrays are sliced by
`offsets`, so a window is an index range and never a copy.

CONTRACT (other parts code against it; change NOTES.md first):
- `attempts` is indexed by `attempt_id` (0..n-1, in experiment then start-time order) and
  has at least: `experiment` (str key of conf data.experiments), `file` (path relative to
  the dataset root), `start_time` (tz-aware UTC timestamp of the first sample),
  `n_samples` (int), `duration_s` (last minus first timestamp, s), `success` (bool; the
  file's label, 1 = success), `contact_index` (int, sample index of first contact within
  the attempt), `contact_time_s` (s from the attempt's first sample).
- `ft` (N, 6) float32 F_x F_y F_z T_x T_y T_z; `t` (N,) float64 seconds since the
  attempt's first sample; `detector` (N, 2) float32 recorded P(success), P(failure),
  NaN where the file has none (reactive files; before the live detector started).
- `offsets` (n_attempts + 1,) int64: attempt i owns rows `offsets[i]:offsets[i+1]`.
"""
