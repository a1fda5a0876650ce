cmake_minimum_required(VERSION 3.0.2)
project(tf_node)

# Only what message generation needs at build time; the other message packages are run-time (Python) deps.
find_package(catkin REQUIRED COMPONENTS message_generation std_msgs geometry_msgs trajectory_msgs)

catkin_python_setup()

add_message_files(FILES
  ActorTiming.msg
  ContactState.msg
  ContactsState.msg
  Episode.msg
  EpisodeStart.msg
  Evaluation.msg
  Experience.msg
  JointTrajectoryControllerState.msg
  LearnerProgress.msg
  LearnerStats.msg
  LinkState.msg
  NodeStatus.msg
  Parameters.msg
  RemoteStats.msg
  TFError.msg
)

add_service_files(FILES
  Checkpoint.srv
  GetStatus.srv
  SetModelState.srv
  SetModelConfiguration.srv
  GetModelState.srv
  SpawnModel.srv
  DeleteModel.srv
  StepWorld.srv
  GetLinkState.srv
  SetLinkState.srv
  ApplyBodyWrench.srv
  SpawnRobot.srv
)

generate_messages(DEPENDENCIES std_msgs geometry_msgs trajectory_msgs)

catkin_package(CATKIN_DEPENDS message_runtime std_msgs geometry_msgs trajectory_msgs)

catkin_install_python(PROGRAMS
  scripts/tf_node
  scripts/tf_node_record
  scripts/demo_world
  scripts/bullet_world
  scripts/spawn_model
  scripts/robot_description
  scripts/reach_eval_ros
  scripts/vdp_explorer
  scripts/tf_node_web
  scripts/tf_node_markers
  test/rostest/vdp_small_check
  test/rostest/remote_three_hosts_check
  test/rostest/remote_learner_group_check
  DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})

install(DIRECTORY launch config transfer_functions DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  # add_rostest(test/rostest/NAME.test) for each integration scenario, one line each.
  add_rostest(test/rostest/tf_node_closed_loop.test)
  add_rostest(test/rostest/tf_node_topics.test)
  add_rostest(test/rostest/sim_husky.test)
  add_rostest(test/rostest/sim_ur10.test)
  add_rostest(test/rostest/sim_realtime.test)
  add_rostest(test/rostest/robot_world.test)
  add_rostest(test/rostest/vdp_small.test)
  add_rostest(test/rostest/rl_small.test)
  add_rostest(test/rostest/reach_closed_loop.test)
  add_rostest(test/rostest/reach_recorder_ros.test)
  add_rostest(test/rostest/bag_replay.test)
  add_rostest(test/rostest/rl_bag.test)
  add_rostest(test/rostest/web_page.test)
  add_rostest(test/rostest/markers.test)
  add_rostest(test/rostest/remote_learner_group.test)
  add_rostest(test/rostest/remote_three_hosts.test)
  add_rostest(test/rostest/fault_fuzz.test)
  add_rostest(test/rostest/fault_learner_kill.test)
  add_rostest(test/rostest/fault_world_respawn.test)
  add_rostest(test/rostest/fault_tf_node_respawn.test)
endif()
