name: crossing
description: The classic ORCA test - sixteen single-drone squads on a circle of radius 150 m, each flying to its antipode, so that all meet in the middle.
seed: 1
arena: {width: 500, height: 500}
dt: 0.05
duration: 200
destinations:
  points: [[100, 250], [111.42, 192.6], [143.93, 143.93], [192.6, 111.42], [250, 100], [307.4, 111.42], [356.07, 143.93], [388.58, 192.6], [400, 250], [388.58, 307.4], [356.07, 356.07], [307.4, 388.58], [250, 400], [192.6, 388.58], [143.93, 356.07], [111.42, 307.4]]
arrival_radius: 5
swarm:
  count: 16
  squad_size: 1
  positions: [[400, 250], [388.58, 307.4], [356.07, 356.07], [307.4, 388.58], [250, 400], [192.6, 388.58], [143.93, 356.07], [111.42, 307.4], [100, 250], [111.42, 192.6], [143.93, 143.93], [192.6, 111.42], [250, 100], [307.4, 111.42], [356.07, 143.93], [388.58, 192.6]]
formation: {shape: queue, spacing: 12, tolerance: 1.5}
