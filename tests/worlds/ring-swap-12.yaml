name: ring-swap-12
seed: 6
arena:
  width: 500.0
duration: 300.0
destinations:
  points:
  - - 100.08
    - 245.12
  - - 118.08
    - 178.6
  - - 178.58
    - 118.09
  - - 251.56
    - 100.01
  - - 329.45
    - 122.77
  - - 380.46
    - 175.97
  - - 399.94
    - 254.35
  - - 376.54
    - 330.55
  - - 328.62
    - 377.75
  - - 256.03
    - 399.88
  - - 171.04
    - 377.53
  - - 116.97
    - 319.31
arrival_radius: 5.0
swarm:
  count: 12
  squad_size: 1
  positions:
  - - 399.92
    - 254.88
  - - 381.92
    - 321.4
  - - 321.42
    - 381.91
  - - 248.44
    - 399.99
  - - 170.55
    - 377.23
  - - 119.54
    - 324.03
  - - 100.06
    - 245.65
  - - 123.46
    - 169.45
  - - 171.38
    - 122.25
  - - 243.97
    - 100.12
  - - 328.96
    - 122.47
  - - 383.03
    - 180.69
description: Twelve drones on a 150 m ring, each at most 0.05 rad off its twelfth,
  swap to the antipode (benchmarks/ring_swaps.py, 2026-12-22, count 12, seed 6). Two pairs once
  flew off side by side.
