"""Topic and metadata names of a recording (one place, used by the writer and the reader)."""

TOPIC_IMAGE = "/camera/{camera}/image_raw"
TOPIC_CAMERA_INFO = "/camera/{camera}/camera_info"
TOPIC_KEYPOINTS = "/camera/{camera}/keypoints_gt"
TOPIC_POSE = "/rig/pose"
TOPIC_SAMPLE = "/rig/sample"
METADATA_NAME = "pipeline"
SPLITS = ("reference", "train", "test")
