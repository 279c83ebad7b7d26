name: ring-swap-20
description: Twenty drones on a 150 m ring, each at most 0.05 rad off its twentieth, swap to the antipode
  with range noise 0.1 m (benchmarks/ring_swaps.py, 2026-12-22, count 20, seed 21). When the ring
  reaches the centre at 19 s, drones 14 and 15, sent back toward each other, once met.
seed: 21
arena:
  width: 500.0
duration: 300.0
destinations:
  points:
  - - 100.15
    - 243.27
  - - 109.78
    - 196.72
  - - 126.27
    - 165.2
  - - 163.84
    - 127.22
  - - 198.68
    - 109.05
  - - 248.2
    - 100.01
  - - 302.5
    - 109.49
  - - 335.95
    - 127.07
  - - 371.02
    - 161.37
  - - 391.54
    - 200.35
  - - 399.99
    - 251.29
  - - 393.25
    - 294.5
  - - 368.18
    - 342.38
  - - 338.03
    - 371.45
  - - 296.02
    - 392.77
  - - 255.68
    - 399.89
  - - 196.93
    - 390.3
  - - 167.83
    - 375.49
  - - 130.08
    - 340.11
  - - 105.91
    - 291.68
arrival_radius: 5.0
swarm:
  count: 20
  squad_size: 1
  positions:
  - - 399.85
    - 256.73
  - - 390.22
    - 303.28
  - - 373.73
    - 334.8
  - - 336.16
    - 372.78
  - - 301.32
    - 390.95
  - - 251.8
    - 399.99
  - - 197.5
    - 390.51
  - - 164.05
    - 372.93
  - - 128.98
    - 338.63
  - - 108.46
    - 299.65
  - - 100.01
    - 248.71
  - - 106.75
    - 205.5
  - - 131.82
    - 157.62
  - - 161.97
    - 128.55
  - - 203.98
    - 107.23
  - - 244.32
    - 100.11
  - - 303.07
    - 109.7
  - - 332.17
    - 124.51
  - - 369.92
    - 159.89
  - - 394.09
    - 208.32
sensors:
  obstacle:
    noise_std: 0.1
