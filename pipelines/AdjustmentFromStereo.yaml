# voxfuse stereo pipeline (run: voxfuse run AdjustmentFromStereo.yaml --kitti DIR | --euroc DIR --out DIR).
# A value is one number / word, or one per clip layout: {kitti: ..., euroc: ...}. The values are voxfuse's
# defaults, and every key each implementation reads is given (test_pipeline checks it).
pipeline: AdjustmentFromStereo
description: ReconstructionFromStereo + bundle adjustment (Ceres) of the last 5 poses and the points of the features tracked across them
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
  - name: features
    implementation: orb_stereo_features
    parameters:
      grid_cols: 16               # the image split into cells so features cover it
      grid_rows: 6
      features_per_cell: 24       # strongest kept per cell (Harris response)
      fast_threshold: 12          # [grey levels]
      pyramid_levels: 4           # ORB scale pyramid, factor 1.2
      max_row_offset_px: 2        # left-right matches on the same row, within this [px]
      min_disparity_px: 1
      max_descriptor_distance: 64 # Hamming distance of 256-bit descriptors
      ratio: 0.8                  # best / second best (Lowe's test)
      subpixel_radius: 5          # SAD window half-size of the sub-pixel disparity [px]; 0 = off
      max_feature_depth_m: 0      # [m]; 0 = max_depth_m
      point_pixel_sigma: 0.5      # a feature's 1-sigma at level 0 [px] (propagated to its point's covariance)
      point_disparity_sigma: 0.5  # [px]
  - name: registration
    implementation: pnp
    parameters:
      max_descriptor_distance: 64
      ratio: 0.8
      fundamental_threshold_px: 1  # F-RANSAC: distance to the epipolar line [px]
      pnp_threshold_px: 2          # PnP RANSAC reprojection error [px]
      pnp_iterations: 200
      min_inliers: 20              # fewer PnP inliers: the frame is lost
      min_inlier_fraction: 0.2     # ... or a lower share of the correspondences
      bidirectional: false         # also PnP backwards, motions averaged
      rng_seed: 24301              # cv::theRNG's state before each RANSAC (results reproducible)
  - name: window
    implementation: bundle_adjustment
    parameters:
      window_size: 5    # poses adjusted together; the oldest anchors the window
      window_links: 2   # each new frame's features are matched to this many frames before it (their tracks extended)
      max_descriptor_distance: 64
      ratio: 0.8
      gate_px: 4        # a match joins a track if its point reprojects within this at the PnP pose [px x 1.2^octave]
      huber_px: 1       # Huber threshold on an observation's (u_left, v, u_right) residual [px x 1.2^octave]
      outlier_px: 3     # after the first solve, observations beyond this are dropped and the window solved again
      iterations: 10    # Levenberg-Marquardt iterations per solve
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
