name: stress-21006
seed: 21006
arena:
  width: 700.0
  height: 500.0
dt: 0.05
duration: 600.0
destination:
- 649.1074386336636
- 165.67225602111665
destinations: null
arrival_radius: 15.0
swarm:
  count: 6
  squad_size: null
  spawn:
    region:
    - - 46.03584856996934
      - 239.15437185567163
    - - 185.0481104444065
      - 393.49599153074394
    min_separation: 8.0
  positions: null
  drone:
    width: 0.5
    cruise_speed: 8.0
    max_speed: 14.0
    max_accel: 4.0
    max_turn_rate: 90.0
    sensor_failsafe: hold
    power:
      P0: 79.86
      Pi: 88.63
      U_tip: 120.0
      v0: 4.03
      d0: 0.6
      rho: 1.225
      s: 0.05
      A: 0.503
      mass: 2.0
formation:
  shape: queue
  spacing: 12.0
  tolerance: 1.5
  reattach: false
sensors:
  obstacle:
    range: 40.0
    fov: 180.0
    beams: 31
    noise_std: 0.0
    dropout: 0.0
  neighbour:
    range: 150.0
safety:
  safe_distance: 2.0
  collision_radius: 12.0
obstacles:
- circle: null
  rectangle: null
  polygon:
  - - 317.99451789946517
    - 112.81404283531924
  - - 307.6423477971517
    - 107.54950763550966
  - - 303.5031027628994
    - 107.3644225026306
  - - 310.4978734577208
    - 100.06495698234116
  - - 321.90816946971165
    - 104.08604410306258
- circle: null
  rectangle: null
  polygon:
  - - 437.5961582073609
    - 439.09567176980886
  - - 417.99143678831615
    - 436.4322570056651
  - - 406.5943294526201
    - 409.4433103168959
  - - 420.34070005806103
    - 414.28990640144497
  - - 442.3981244833618
    - 425.29710545697276
- circle: null
  rectangle: null
  polygon:
  - - 403.0335734425646
    - 55.87187645785448
  - - 385.08722188596136
    - 55.51657911782865
  - - 373.6864648936775
    - 65.69737100318792
  - - 376.9026133477831
    - 46.66715152559701
  - - 403.01384582159994
    - 40.44456507599101
- circle:
    center:
    - 347.447319080033
    - 466.60528203228836
    radius: 14.413254796351644
  rectangle: null
  polygon: null
- circle:
    center:
    - 234.66711323689486
    - 217.95280409717222
    radius: 9.927760332450617
  rectangle: null
  polygon: null
- circle:
    center:
    - 496.56356293818374
    - 247.58674657466568
    radius: 19.843325794076275
  rectangle: null
  polygon: null
- circle: null
  rectangle:
    center:
    - 222.79686725081515
    - 467.6973428889975
    size:
    - 23.61775585343023
    - 24.58193769281347
    angle: 125.29007182093132
  polygon: null
- circle: null
  rectangle:
    center:
    - 499.05592309875385
    - 354.74288415713113
    size:
    - 39.16827431016079
    - 6.15387003343107
    angle: 29.821237626124177
  polygon: null
- circle:
    center:
    - 219.00256802611017
    - 319.7851838029599
    radius: 7.7398638568265286
  rectangle: null
  polygon: null
- circle: null
  rectangle:
    center:
    - 217.99393965653758
    - 313.06680619207276
    size:
    - 27.236525102021634
    - 8.398253581774831
    angle: 131.50821989007326
  polygon: null
- circle:
    center:
    - 317.95338197288595
    - 357.05086802919385
    radius: 7.166598760986343
  rectangle: null
  polygon: null
- circle:
    center:
    - 370.09558420024996
    - 474.1934580025004
    radius: 6.685081564910165
  rectangle: null
  polygon: null
- circle: null
  rectangle:
    center:
    - 466.8711061544268
    - 443.23127530493105
    size:
    - 27.433711318425146
    - 7.417279571938812
    angle: 99.82322964287802
  polygon: null
- circle: null
  rectangle: null
  polygon:
  - - 318.2219944372894
    - 109.01060561249496
  - - 309.3494072092159
    - 109.0362341846679
  - - 311.8171145413601
    - 120.6308844765532
  - - 298.52745158348176
    - 114.35863660213548
  - - 291.34594823567073
    - 120.07982596219838
  - - 295.6140291733513
    - 111.7688006996885
  - - 294.1518057561145
    - 93.21011828138859
  - - 299.9159567535038
    - 100.31324372108512
- circle: null
  rectangle:
    center:
    - 350.9868559035328
    - 384.29983844737296
    size:
    - 24.75544275850685
    - 30.121462374715062
    angle: 115.18616403084823
  polygon: null
- circle: null
  rectangle:
    center:
    - 311.3065713138982
    - 419.9061129043032
    size:
    - 33.73898203137238
    - 28.5229442902384
    angle: 152.6318519143212
  polygon: null
obstacle_field: null
controller:
  name: coaware
  params: {}
faults: []
record_every: 1
description: ''
