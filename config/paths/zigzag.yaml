# A 10 cm zig-zag on the table at the home point (R0 = base_link, m): teeth 2 cm along x0,
# +-1 cm in y0, the demo's (surface_scan). The orientation is the tip's; no stamps: the
# task commander goes at its speed_mps. scripts/task_spec path --file config/paths/zigzag.yaml
# --newtons 5 --wait
frame_id: base_link
poses:
  - [0.500, -0.150, 0.250]
  - [0.520, -0.140, 0.250]
  - [0.540, -0.160, 0.250]
  - [0.560, -0.140, 0.250]
  - [0.580, -0.160, 0.250]
  - [0.600, -0.150, 0.250]
