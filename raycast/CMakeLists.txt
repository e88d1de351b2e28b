# Embree ray casting shared by the renderer, the trajectories' collision
# checker and eval: one device policy, plain triangles in.
simslam_module(raycast simslam_core embree)
