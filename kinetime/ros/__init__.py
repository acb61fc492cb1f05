"""Trajectories in and out the way robot cells use them: ROS 2 bags (:mod:`.bag`,
:mod:`.bag_reader`), FollowJointTrajectory goals (:mod:`.goal`) and controller files
(:mod:`.controller`). ``rosbags`` is imported only by the runs that read or write a bag
(:mod:`.requirements`); this package's import loads nothing heavy."""
