# DDS Security (deploy/README.md, "DDS Security"): certificates made by
# deploy/security/make-certs.sh into a temporary folder by each test, never checked in.
# A participant without a certificate and one without write permission are kept out; bad
# security files stop a component (and nsteer launch) at start, naming the file and the cause.
nsteer_add_test(security_access_test SOURCES security_access_test.cpp DEPS nsteer::test_support nsteer::msgs
  LABELS security integration TIMEOUT 60)
nsteer_add_test(security_bad_input_test SOURCES security_bad_input_test.cpp DEPS nsteer::test_support
  LABELS security integration TIMEOUT 60)
add_dependencies(security_bad_input_test nsteer nsteer_robot_driver nsteer_health_monitor)
# launch_configs/sim_gelatin_secure.yaml (the simulated system grouped into four processes, one
# identity each) with `security: {dir: ...}`: the secure simulated system completes one short
# insertion (as sim_launch_test); 16-20 s here at load 2-7 (21 of 24 runs passed; the 3 failures,
# at load 10-15, were the control loop's: robot_state older than 0.15 s, commands expired). The
# 14-process sim_gelatin.yaml with an identity per process does not work: some PKI-DH handshakes
# never complete (deploy/README.md, "DDS Security"; bench_secure_discovery measures it). Even with
# five participants one handshake now and then stalls for good (in 1 of those 24 runs, and once in
# a clean-clone CI run: em_tracker and ft_sensor never got sim/truth): the test stops a start
# whose runner has not sent START 30 s after the launch started (a normal start sends it after
# 4-6 s, 16 s at load 15), prints the nodes it still waited for, and starts again, at most 3
# starts. TIMEOUT: two stuck starts (30 s + up to 10 s to stop each) and a full run (100 s at
# most) = 180 s, plus the certificates and margin.
nsteer_add_test(secure_sim_launch_test SOURCES secure_sim_launch_test.cpp DEPS nsteer::test_support yaml-cpp
  LABELS security integration TIMEOUT 210 RUN_SERIAL)
# Every process of the file has several components: `nsteer launch` runs each as `nsteer run`.
add_dependencies(secure_sim_launch_test nsteer)
