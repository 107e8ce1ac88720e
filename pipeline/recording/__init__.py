"""Recordings: acquisitions as MCAP files in ROS 2 (CDR) message encoding.

Layout of a recording (see DESIGN.md, "Stage contracts"):

====================================  =================================  ==========================
topic                                 type                               content
====================================  =================================  ==========================
``/camera/{left,right}/image_raw``    sensor_msgs/msg/Image              mono8 frame
``/camera/{left,right}/camera_info``  sensor_msgs/msg/CameraInfo         pinhole K, P (ROS stereo)
``/rig/pose``                         geometry_msgs/msg/PoseStamped      rig in the reference frame
                                                                         (metres, as ROS wants)
``/rig/sample``                       pipeline_msgs/msg/Sample           index, split, displacement
                                                                         (mm, deg)
``/camera/{left,right}/keypoints_gt`` pipeline_msgs/msg/Keypoints2D      exact projections (sim)
====================================  =================================  ==========================

All messages of one sample carry the capture's stamp in their header and as log time. The
reference frame is the sample with ``split == "reference"`` (index 0 in an acquisition). An
MCAP metadata record named ``pipeline`` holds the dataset, scene, software version and the
params it was made with.

A recording made elsewhere (any ROS 2 MCAP) is converted into this layout by
:mod:`pipeline.recording.importer` (``imports.<name>``): its samples keep the order of its
stereo pairs, its camera_info is the params camera's, and it has no keypoints.

Import the parts from their modules (:mod:`.reader`: ``read_recording``; :mod:`.writer`:
``RecordingWriter``): the package itself imports nothing, so that reading a recording does
not load the writer and the robot types it records.
"""
