# CIRS pool blueprint, the paper's vertical trial (§7.3, Fig. 22): a transect along the pool's
# long axis over its "V" bottom, δv = 2 m. It starts over the south ramp, descends it, follows
# the 5 m flat, climbs the north ramp and ends over it; the sonar scans the vertical plane and
# faces the opposite ramp and the far wall. Keys not given take their defaults
# (docs/mission-reference.md); the values given say why.
schema: auvcover/mission/1
name: pool_vertical
type: transect
seed: 0
world:
  source: ../bathymetry/pool.obj
  file_frame: ned
vehicle:
  safety_margin_m: 0.25  # δv 2 m along z on a 45° ramp leaves ~0.5 m to the hull's corner; half of that
current:
  north_mps: 0.0  # indoor tank: no current
  east_mps: 0.0  # indoor tank: no current
  gust_mps: 0.01  # residual circulation (thruster wash)
navigation:
  gps_max_depth_m: 0.0  # indoor tank: no GPS; the estimate starts at the launch pose
sonar:
  max_range_m: 10.0  # a 16 x 8 m tank
mapping:
  resolution_m: 0.1  # a 16 x 8 m tank: 0.1 m cells give the regions enough cells
control:
  vertical:
    offset_m: 2.0  # the 1 m-deep ends are out of reach: the transect runs from ramp to ramp
transect:
  start_ne_m: [-3.5, 0.0]  # over the south ramp, where the floor is 3.4 m deep
  start_depth_m: 1.2  # the dive ends within executor.waypoint_tolerance_m (0.5 m) of it; the floor must then be in the bottom region (3.5 m below the vehicle)
  heading_deg: 0.0
  length_m: 7.0  # ends at north 3.5 m, over the north ramp (3.4 m deep)
