# quadnav sense REFERENCE.csv --log SENSORS.csv --setup configs/sense-broad-ranges.yaml --out DIR
# The IR setup of the semi-real BROAD trials (../shared/data/broad-ranges/README.md): the 5 x 5 x 3 m
# room, the six rangers of the defaults (sensors.ir: GP2Y0A700K0F, 1.0-5.5 m, 70 Hz, noise 0.1 m, at
# the App. C mounting points) with Z1 the fused pair (GP2Y0A02YK below 1 m: 0.2-5.5 m in all), whose
# near sensor also samples at 70 Hz as the README's rangers do (the thesis's GP2Y0A02YK: 26 Hz).
# Keys: room, sensors and seed of the scenario format (docs/sensors.md, "Sensors along a recorded
# trajectory").
seed: 1
room: {x_room_m: 5.0, y_room_m: 5.0, z_room_m: 3.0, psi_room_deg: 0.0}
sensors:
  ir:
    Z1:
      near: {rate_hz: 70.0}
