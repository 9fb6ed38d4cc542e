# The thesis's static precision test (5.3): a dummy head moved along a ruler every 10 cm over +-40 cm
# in x and y and +-20 cm in z around the sweet spot, 20 frames at each mark. Marks outside the rig's
# combined view come out with visible = 0 in truth.csv.
#   headtrack simulate --scene stages/sim/scenes/ruler_dummy.yml --out ruler
frames: 460
seed: 3
people:
  - name: dummy
    type: orl
    subject: 1
    view: 1
    trajectory: {type: ruler, axis: xyz, step_mm: 100, frames_per_step: 20}
sensor: {noise_sigma: 1.0}
