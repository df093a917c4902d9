// All TSDF integrators: depth images and lidar scans.
#pragma once

#include <voxfuse/fusion/integrate_depth.hpp>
#include <voxfuse/fusion/integrate_scan.hpp>
#include <voxfuse/fusion/integration_config.hpp>
