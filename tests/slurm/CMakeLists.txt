# The one-node Slurm proof (tools/slurm_local.sh, docs/slurm.md): a sharded
# generate and a suite through a real slurmctld + slurmd started here and
# stopped after; skipped (exit 77) where Slurm cannot start (not installed,
# not root).
add_test(NAME slurm.one_node
         COMMAND bash ${PROJECT_SOURCE_DIR}/tools/slurm_local.sh --simslam $<TARGET_FILE:simslam>
                 --suite ${CMAKE_CURRENT_SOURCE_DIR}/suite.yaml)
simslam_timeout(timeout 300)
set_tests_properties(slurm.one_node PROPERTIES LABELS slurm TIMEOUT ${timeout} SKIP_RETURN_CODE 77)
