# The target user's training recording (thesis 5.2.1): 512 frames of slow head poses near the sweet
# spot, slightly behind it, with the video person's real pose changes.
#   headtrack simulate --scene stages/sim/scenes/training.yml --out train
frames: 512
seed: 1
background: {type: middlebury, name: teddy}
people:
  - name: target
    type: video
    video: $DATA/faces/video/franck.mp4
    start_frame: 0
    trajectory: {type: training}
sensor: {vignetting: 0.15, gain_sigma: 0.01, offset: 3, noise_sigma: 1.5, exposure_right: 1.08}
