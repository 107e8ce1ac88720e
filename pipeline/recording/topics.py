"""Topic and metadata names of a recording (one place, used by the writer and the reader)."""

TOPIC_IMAGE = "/camera/{camera}/image_raw"
TOPIC_CAMERA_INFO = "/camera/{camera}/camera_info"
TOPIC_KEYPOINTS = "/camera/{camera}/keypoints_gt"
TOPIC_POSE = "/rig/pose"
TOPIC_SAMPLE = "/rig/sample"
TOPIC_TF = "/tf"  # reference → rig at each sample whose rig pose is known (REP 105 style tree)
TOPIC_TF_STATIC = "/tf_static"  # rig → camera_<name>: where the cameras sit on the rig
FRAME_REFERENCE, FRAME_RIG = "reference", "rig"
CAMERA_FRAME = "camera_{camera}"
METADATA_NAME = "pipeline"
# reference_repeat: captures about the reference pose (datasets.<name>.reference_repeats)
SPLITS = ("reference", "reference_repeat", "train", "test")
