# The two commands: `make demo` and `make test`. Each runs the idempotent set-up first.
SHELL := /bin/bash
RUN := tools/run.sh
# The rostest files, the longest first (tools/rostests.sh runs two at a time in this order, so the long ones
# do not end alone); a file left off this list still runs, last.
ROSTESTS_FIRST := remote_three_hosts vdp_small remote_learner_group rl_bag rl_small fault_tf_node_respawn \
                  robot_world web_page fault_world_respawn bag_replay sim_husky reach_closed_loop tf_node_topics \
                  fault_learner_kill markers tf_node_closed_loop fault_fuzz sim_ur10 sim_realtime
ROSTESTS := $(foreach t,$(ROSTESTS_FIRST),test/rostest/$(t).test) \
            $(filter-out $(foreach t,$(ROSTESTS_FIRST),test/rostest/$(t).test),$(sort $(wildcard test/rostest/*.test)))

.PHONY: setup demo demo-linear test unit rostest rostest-stress launches vdp vdp-bag reach rl bench bench-web web-screenshots \
        rviz-screenshots bag-bench distributed husky-tracking sim-bench rl-panda rl-bench rl-profile soak checkpoint-bench clean

setup:
	@bash tools/setup.sh

demo: setup
	$(RUN) python -m tf_node.demo

# The smallest closed loop, for a minute: tf_node learning demo_world's hidden linear controller.
demo-linear: setup
	-$(RUN) timeout --signal=INT 60 roslaunch tf_node demo_linear.launch

test: setup unit rostest launches

# Two workers (pytest-xdist): on one, the tier waits on the processes and nodes it starts a quarter of its time.
unit: setup
	$(RUN) python -m pytest -q -n 2 test/unit

# Two rostests at a time, each on a master of its own (tools/rostests.sh). The end names the failed files.
# tools/rostests.sh --stress FILE... runs each file 3 times beside two busy processes (make rostest-stress).
rostest: setup
	@tools/rostests.sh $(ROSTESTS)

rostest-stress: setup
	@tools/rostests.sh --stress $(ROSTESTS)

# Every `roslaunch tf_node ...` command of README.md and docs/*.md, started in a copy of the checkout without
# data/ (a fresh clone), each on a master of its own, two at a time, until it is up (~2 min; issue #28).
launches: setup
	$(RUN) python -m tf_node.testing.launches

vdp: setup
	$(RUN) python -m tf_node.studies.vdp.run_all --config config/vdp_full.yaml

# The VDP study's bag stages alone (record the exact-field drive, train offline from it), then the evaluation
# over what work_dir holds (run make vdp once first for the other stages).
vdp-bag: setup
	$(RUN) python -m tf_node.studies.vdp.bag --config config/vdp_full.yaml
	$(RUN) python -m tf_node.studies.vdp.evaluate --config config/vdp_full.yaml

reach: setup
	$(RUN) python -m tf_node.studies.reach.run_all --config config/reach_full.yaml

# Case study 3: TD3 and SAC in tf_node over ROS (2 worlds, one replay) beside Stable-Baselines3's, 3 seeds per task
# and algorithm; results/rl/summary.json, summary.md (the README's tables), husky_goal.png and ur10_reach.png
rl: setup
	$(RUN) python -m tf_node.studies.rl.run_all --config config/rl_full.yaml

# The Panda reaching study (issue #26): pybullet_data's Panda in the generic world, tf_node over ROS beside SB3,
# 3 seeds each (~15 min); results/rl_panda/summary.json and panda_reach.png
rl-panda: setup
	$(RUN) python -m tf_node.studies.rl.run_all --config config/rl_panda.yaml

# The RL update's floor (issue #29, ~10 min): ms per gradient update of tf_node's TD3 and SAC beside SB3's
# train(gradient_steps=1), at the study's sizes and SB3's defaults, one thread, interleaved rounds; make rl's
# wall per 1,000 env steps as a multiple of it; results/rl/floor.json and floor.png
rl-bench: setup
	$(RUN) python -m tf_node.bench.rl_floor --out results/rl

# Where make rl's time goes (issue #29, ~1 min): one husky_goal TD3 seed of 3,000 env steps over ROS, each process's
# CPU from /proc and the learner's and actors' counters; results/rl/profile.json and profile.png
rl-profile: setup
	$(RUN) python -m tf_node.bench.rl_profile --out results/rl

bench: setup
	$(RUN) python -m tf_node.bench.run --out results/bench

# The actor loop with and without the web page open and plotting, alternating (~3 min): results/web/bench.json
bench-web: setup
	flock /tmp/tf_node_ros.lock $(RUN) python -m tf_node.bench.web --out results/web

# The browser tests again, keeping their screenshots (results/web/page.png, page_error_marker.png, and the RL
# plots of rl_small.test: page_rl.png), and the page of the reaching closed loop with the UR10's camera
# (results/web/page_reach.png)
web-screenshots: setup
	flock /tmp/tf_node_ros.lock $(RUN) rostest tf_node web_page.test screenshot_dir:=$(CURDIR)/results/web
	flock /tmp/tf_node_ros.lock $(RUN) rostest tf_node rl_small.test screenshot_dir:=$(CURDIR)/results/web
	flock /tmp/tf_node_ros.lock $(RUN) python -m tf_node.web.screenshot --out results/web

# rviz under Xvfb (software GL) with each study running: results/rviz/vdp.png, reach.png (~2 min)
rviz-screenshots: setup
	flock /tmp/tf_node_ros.lock $(RUN) python -m tf_node.viz.screenshot --out results/rviz

# How the bullet Husky follows cmd_vel over a grid of Twists (~30 s): results/husky/tracking.{json,md,png}
husky-tracking: setup
	$(RUN) python -m tf_node.sim.husky_tracking --out results/husky

# What the generic bullet world costs (~1 min): steps/s of each world (Husky, UR10, Panda, iiwa, Husky with a
# laser), each sensor's share of a control period, generic against the thesis's classes; results/sim/bench.{json,png}
sim-bench: setup
	$(RUN) python -m tf_node.sim.bench --out results/sim

# Bags through the node's TFs: read speeds of both readers and the cache, results/rosbag/read.json (~2 min).
bag-bench: setup
	$(RUN) python -m tf_node.bench.bags --out results/rosbag

# Remote actors on network-namespace hosts (root): message sizes, parameter lag by model size, experience
# ingest, 1/2/4 actor hosts; results/distributed/summary.json and distributed.png (~6 min).
distributed: setup
	flock /tmp/tf_node_ros.lock $(RUN) python -m tf_node.bench.distributed --out results/distributed \
	  --vdp-work-dir data/vdp/full

# Issue #14: 30 min of the VDP online loop under TF edits, fuzz bursts, learner kills and checkpoints;
# results/reliability/summary.json and soak.png. SOAK_MINUTES=2 for a short one (kills and windows scale down).
SOAK_MINUTES ?= 30
soak: setup
	flock /tmp/tf_node_ros.lock $(RUN) python -m tf_node.studies.soak --out results/reliability --minutes $(SOAK_MINUTES) \
	  $(if $(filter 30,$(SOAK_MINUTES)),,--kill_every_s 60 --window_s 60)

# What an automatic checkpoint of a 20x500 MLP and a full 100,000-sample replay costs the actor loop (~2 min):
# results/reliability/checkpoint_cost.json
checkpoint-bench: setup
	$(RUN) python -m tf_node.bench.checkpoint --out results/reliability

clean:
	rm -rf .catkin_ws .pytest_cache
