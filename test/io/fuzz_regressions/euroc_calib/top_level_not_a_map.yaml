%YAML:1.ensor extrinsics w%YAML:1.rt. the body0
-