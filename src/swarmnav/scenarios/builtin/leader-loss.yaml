name: leader-loss
description: The leader is lost at t = 30 s; the fail-safe makes drone 2 lead and the others still arrive.
seed: 1
arena: {width: 700, height: 500}
duration: 400
destination: [650, 250]
swarm:
  count: 5
  spawn: {region: [[20, 150], [160, 350]], min_separation: 8}
obstacles:
  - {circle: {center: [420, 250], radius: 15}}
faults:
  - {time: 30, drone: 1, kind: lost}
