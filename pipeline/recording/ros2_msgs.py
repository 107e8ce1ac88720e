"""ROS 2 message definitions written into the MCAP schemas.

The standard ones are the ROS 2 (Humble and later) definitions of sensor_msgs,
geometry_msgs and tf2_msgs, in the concatenated form that ``ros2 bag record`` stores, so ROS 2 tools,
Foxglove and ``rerun file.mcap`` decode them. ``pipeline_msgs`` holds the two types of our
own: the sample label and, for simulated scenes, the exact keypoint projections.
"""

from __future__ import annotations

_SEP = "=" * 80 + "\n"

_TIME = "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n"
_HEADER = "MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n"


def _with(main: str, *deps: str) -> str:
    return main + "".join(_SEP + d for d in deps)


IMAGE = "sensor_msgs/msg/Image"
CAMERA_INFO = "sensor_msgs/msg/CameraInfo"
POSE_STAMPED = "geometry_msgs/msg/PoseStamped"
TF_MESSAGE = "tf2_msgs/msg/TFMessage"
SAMPLE = "pipeline_msgs/msg/Sample"
KEYPOINTS = "pipeline_msgs/msg/Keypoints2D"

MSGDEFS: dict[str, str] = {
    IMAGE: _with(
        "std_msgs/Header header\nuint32 height\nuint32 width\nstring encoding\n"
        "uint8 is_bigendian\nuint32 step\nuint8[] data\n",
        _HEADER,
        _TIME,
    ),
    CAMERA_INFO: _with(
        "std_msgs/Header header\nuint32 height\nuint32 width\nstring distortion_model\n"
        "float64[] d\nfloat64[9] k\nfloat64[9] r\nfloat64[12] p\nuint32 binning_x\n"
        "uint32 binning_y\nsensor_msgs/RegionOfInterest roi\n",
        _HEADER,
        _TIME,
        "MSG: sensor_msgs/RegionOfInterest\nuint32 x_offset\nuint32 y_offset\nuint32 height\n"
        "uint32 width\nbool do_rectify\n",
    ),
    POSE_STAMPED: _with(
        "std_msgs/Header header\ngeometry_msgs/Pose pose\n",
        _HEADER,
        _TIME,
        "MSG: geometry_msgs/Pose\ngeometry_msgs/Point position\ngeometry_msgs/Quaternion orientation\n",
        "MSG: geometry_msgs/Point\nfloat64 x\nfloat64 y\nfloat64 z\n",
        "MSG: geometry_msgs/Quaternion\nfloat64 x\nfloat64 y\nfloat64 z\nfloat64 w\n",
    ),
    TF_MESSAGE: _with(
        "geometry_msgs/TransformStamped[] transforms\n",
        "MSG: geometry_msgs/TransformStamped\nstd_msgs/Header header\nstring child_frame_id\n"
        "geometry_msgs/Transform transform\n",
        _HEADER,
        _TIME,
        "MSG: geometry_msgs/Transform\ngeometry_msgs/Vector3 translation\ngeometry_msgs/Quaternion rotation\n",
        "MSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n",
        "MSG: geometry_msgs/Quaternion\nfloat64 x\nfloat64 y\nfloat64 z\nfloat64 w\n",
    ),
    SAMPLE: _with(
        "std_msgs/Header header\nuint32 index\nstring split\nfloat64 tx_mm\nfloat64 ty_mm\n"
        "float64 tz_mm\nfloat64 rx_deg\nfloat64 ry_deg\nfloat64 rz_deg\n"
        "float64 rotation_center_mm\n",
        _HEADER,
        _TIME,
    ),
    KEYPOINTS: _with("std_msgs/Header header\nfloat64[] u\nfloat64[] v\n", _HEADER, _TIME),
}
