# Detection tuning on fused simulator engines; they share the engine fixture of test/recognition.
if(TARGET voxfuse_fusion AND TARGET voxfuse_sim)
  foreach(tool eval_detect_sim diag_keypoints_sim diag_grouping_sim)
    voxfuse_add_executable(${tool} SOURCES ${tool}.cpp DEPS voxfuse::recognition voxfuse::fusion voxfuse::sim)
    target_include_directories(${tool} PRIVATE ${PROJECT_SOURCE_DIR}/test/recognition)
  endforeach()
endif()
