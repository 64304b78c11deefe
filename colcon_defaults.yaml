# `colcon build` in the repository root builds both packages (colcon stops descending at
# the first package, so the nested interface package is listed explicitly).
build:
  base-paths: [".", "ma1400_ik_interfaces"]
