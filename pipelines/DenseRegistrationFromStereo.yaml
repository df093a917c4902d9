# voxfuse stereo pipeline (run: voxfuse run DenseRegistrationFromStereo.yaml --kitti DIR | --euroc DIR --out DIR).
# A value is one number / word, or one per clip layout: {kitti: ..., euroc: ...}. The values are voxfuse's
# defaults, and every key each implementation reads is given (test_pipeline checks it).
pipeline: DenseRegistrationFromStereo
description: point-to-plane ICP between consecutive stereo clouds, then fused
map:
  voxel_size_m: {kitti: 0.1, euroc: 0.02}  # the TSDF volume [m]
  truncation_m: 0                          # [m]; 0 = 4 voxels
motion_model:
  constant_velocity: true  # trackers start from the last motion
  lost_frames: hold        # hold: keep the last tracked frame as reference; coast: move on with the prediction
stages:
  - name: disparity
    implementation: stereo_depth
    parameters:
      method: voxfuse                           # voxfuse (census + 8-path SGM), bm or sgbm (OpenCV)
      num_disparities: {kitti: 128, euroc: 64}  # disparities 0..N-1 are searched
      min_depth_m: {kitti: 1.0, euroc: 0.3}     # nearer matched pixels are not used [m]
      max_depth_m: {kitti: 40, euroc: 6}        # farther ones neither (stereo's error grows with z^2) [m]
  - name: registration
    implementation: icp
    parameters:
      pixel_stride: 2                                # the cloud: every n-th matched pixel in u and v
      max_registration_depth_m: {kitti: 25, euroc: 0}  # farther pixels are left out of the clouds [m]; 0 = max_depth_m
      cloud_voxel_m: 0                               # both clouds voxel-downsampled to this [m]; 0 = 2 map voxels
      objective: plane                               # plane (point-to-plane), symmetric or gicp
      min_used_fraction: 0.2                         # fewer source points used: the frame is lost
  - name: fusion
    implementation: tsdf_fusion
    parameters:
      max_weight: 64  # a voxel's weight saturates here
  - name: elevation
    implementation: elevation_fusion
    parameters:
      cell_size_m: {kitti: 0.2, euroc: 0.04}  # DEM cell edge [m] (two voxels)
      up_world: "0 -1 0"                      # the first left camera's up (both rigs ride level: -y)
      max_depth_m: {kitti: 25, euroc: 6}      # farther points are left out of the DEM [m]
      pixel_stride: 2                         # every n-th matched pixel in u and v
      disparity_sigma_px: 0.5                 # 1-sigma disparity error, propagated to each point's height
