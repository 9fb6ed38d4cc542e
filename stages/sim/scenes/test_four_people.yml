# A test recording: the target (other frames of the training video) and three other people, one of
# whom passes in front of the target, one who leaves the view and comes back.
#   headtrack simulate --scene stages/sim/scenes/test_four_people.yml --out test
frames: 512
seed: 2
background: {type: middlebury, name: cones}
people:
  - name: target
    type: video
    start_frame: 1200
    trajectory: {type: sweep, from: [0, 0, 1500], to: [300, -40, 1700], period_s: 10}
  - name: passer_by
    type: orl
    subject: 12
    view: 3
    trajectory: {type: sweep, from: [-500, 20, 1200], to: [800, 20, 1200], period_s: 12}
  - name: background_person
    type: orl
    subject: 27
    view: 5
    trajectory: {type: sweep, from: [500, -80, 2400], to: [-100, -60, 2300], period_s: 15}
  - name: leaver
    type: face
    image: $DATA/faces/dlib_pascal/2008_001009.jpg
    rect: [145, 79, 76, 76]
    face_width_mm: 150
    trajectory: {type: exit, center: [150, 60, 2000], axis: x, period_s: 9}
sensor: {vignetting: 0.15, gain_sigma: 0.01, offset: 3, noise_sigma: 1.5, exposure_right: 1.08, shutter_ms: 8}
