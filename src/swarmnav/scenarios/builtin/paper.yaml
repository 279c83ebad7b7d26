name: paper
description: The paper's experiment - five drones past a single obstacle, a passable gap, a too narrow gap and a wall larger than the sensor's view.
seed: 1
arena: {width: 700, height: 500}
dt: 0.05
duration: 600
destination: [650, 250]
arrival_radius: 15
swarm:
  count: 5
  spawn: {region: [[20, 170], [140, 330]], min_separation: 8}   # every drone starts within neighbour range of most others
  drone: {width: 0.5, cruise_speed: 8, max_speed: 14, max_accel: 4, max_turn_rate: 90}
formation: {shape: queue, spacing: 12, tolerance: 1.5}
sensors:
  obstacle: {range: 40, fov: 180, beams: 31, noise_std: 0.0}
  neighbour: {range: 150}
safety: {safe_distance: 2.0, collision_radius: 12}
obstacles:
  - {circle: {center: [260, 250], radius: 18}}                       # a single obstacle
  - {rectangle: {center: [360, 212], size: [16, 44], angle: 0}}      # two with a 16 m gap
  - {rectangle: {center: [360, 288], size: [16, 44], angle: 0}}
  - {rectangle: {center: [460, 233.5], size: [14, 30], angle: 0}}    # two with a 3 m gap
  - {circle: {center: [460, 265], radius: 13.5}}
  - {polygon: [[560, 150], [575, 150], [575, 345], [560, 345], [560, 300], [552, 290], [560, 280]]}  # a wall wider than the sensor's view (concave)
controller: {name: coaware}
