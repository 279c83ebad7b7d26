name: narrow
description: Two obstacles 3 m apart, too narrow to pass between (2 fs + du = 4.5 m); the queue goes around both.
seed: 1
arena: {width: 700, height: 500}
duration: 300
destination: [650, 250]
swarm:
  count: 5
  spawn: {region: [[20, 180], [140, 320]], min_separation: 8}
obstacles:
  - {rectangle: {center: [350, 237], size: [16, 23]}}
  - {rectangle: {center: [350, 263], size: [16, 23]}}
