// ROS 2 (Jazzy) .msg definitions of the types the fixture writer converts, written out by hand
// with the fields, constants and defaults of ros2/common_interfaces; the comments are our own.
// Types from the same package are named without their package, as in the real .msg files, so a
// reader has to resolve them the way rosbag2 does.

export const MSGS = {
  "builtin_interfaces/Time": `# A point in time: seconds and nanoseconds since the epoch.
int32 sec
uint32 nanosec # in [0, 1e9)
`,
  "std_msgs/Header": `# Stamp and coordinate frame of stamped data (ROS 2: no seq).
builtin_interfaces/Time stamp
string frame_id
`,
  "geometry_msgs/Point": `float64 x
float64 y
float64 z
`,
  "geometry_msgs/Vector3": `float64 x
float64 y
float64 z
`,
  "geometry_msgs/Quaternion": `# Orientation as a quaternion; the defaults are the identity.
float64 x 0
float64 y 0
float64 z 0
float64 w 1
`,
  "geometry_msgs/Pose": `Point position
Quaternion orientation
`,
  "geometry_msgs/PoseWithCovariance": `Pose pose
# Row-major 6x6 covariance of (x, y, z, rot x, rot y, rot z).
float64[36] covariance
`,
  "geometry_msgs/Twist": `Vector3 linear
Vector3 angular
`,
  "geometry_msgs/TwistWithCovariance": `Twist twist
float64[36] covariance
`,
  "geometry_msgs/PoseStamped": `std_msgs/Header header
Pose pose
`,
  "geometry_msgs/PoseWithCovarianceStamped": `std_msgs/Header header
PoseWithCovariance pose
`,
  "geometry_msgs/Transform": `Vector3 translation
Quaternion rotation
`,
  "geometry_msgs/TransformStamped": `std_msgs/Header header
string child_frame_id # the frame this transform maps from
Transform transform
`,
  "tf2_msgs/TFMessage": `geometry_msgs/TransformStamped[] transforms
`,
  "nav_msgs/Odometry": `# Pose in header.frame_id, twist in child_frame_id.
std_msgs/Header header
string child_frame_id
geometry_msgs/PoseWithCovariance pose
geometry_msgs/TwistWithCovariance twist
`,
  "sensor_msgs/Imu": `std_msgs/Header header

geometry_msgs/Quaternion orientation
float64[9] orientation_covariance # row major about x, y, z

geometry_msgs/Vector3 angular_velocity
float64[9] angular_velocity_covariance

geometry_msgs/Vector3 linear_acceleration
float64[9] linear_acceleration_covariance
`,
  "sensor_msgs/JointState": `std_msgs/Header header

string[] name
float64[] position
float64[] velocity
float64[] effort
`,
  "sensor_msgs/NavSatStatus": `# Fix status of a satellite navigation receiver.
int8 STATUS_UNKNOWN = -2
int8 STATUS_NO_FIX = -1
int8 STATUS_FIX = 0
int8 STATUS_SBAS_FIX = 1
int8 STATUS_GBAS_FIX = 2

int8 status

uint16 SERVICE_GPS = 1
uint16 SERVICE_GLONASS = 2
uint16 SERVICE_COMPASS = 4
uint16 SERVICE_GALILEO = 8

uint16 service
`,
  "sensor_msgs/NavSatFix": `std_msgs/Header header

NavSatStatus status

float64 latitude
float64 longitude
float64 altitude

float64[9] position_covariance

uint8 COVARIANCE_TYPE_UNKNOWN = 0
uint8 COVARIANCE_TYPE_APPROXIMATED = 1
uint8 COVARIANCE_TYPE_DIAGONAL_KNOWN = 2
uint8 COVARIANCE_TYPE_KNOWN = 3

uint8 position_covariance_type
`,
  "sensor_msgs/PointField": `# One field of a PointCloud2 point.
uint8 INT8    = 1
uint8 UINT8   = 2
uint8 INT16   = 3
uint8 UINT16  = 4
uint8 INT32   = 5
uint8 UINT32  = 6
uint8 FLOAT32 = 7
uint8 FLOAT64 = 8

string name
uint32 offset
uint8  datatype
uint32 count
`,
  "sensor_msgs/PointCloud2": `# N-dimensional points; height 1 for an unordered cloud.
std_msgs/Header header

uint32 height
uint32 width

PointField[] fields

bool    is_bigendian # of the point data, not of the CDR encoding
uint32  point_step
uint32  row_step
uint8[] data

bool is_dense
`,
};

const PRIMITIVES = new Set(["bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16",
  "uint16", "int32", "uint32", "int64", "uint64", "string", "wstring"]);

// Field types a definition refers to, as rosbag2 spells them: unqualified ones get the package.
function dependencies(text, pkg) {
  const deps = new Set();
  for (const raw of text.split("\n")) {
    const line = raw.replace(/#.*/, "").trim();
    if (!line) continue;
    const type = line.split(/\s+/)[0].replace(/\[.*\]$/, "").replace(/<=\d+$/, "");
    if (!PRIMITIVES.has(type)) deps.add(type.includes("/") ? type : `${pkg}/${type}`);
  }
  return [...deps].sort(); // rosbag2 keeps them in a std::set
}

// The ros2msg text rosbag2 stores for a type ("sensor_msgs/msg/Imu"): its own .msg, then each
// dependency once, depth first, after a line of 80 '=' and "MSG: pkg/Type" (no "/msg/": rosbag2's
// LocalMessageDefinitionSource prints the name as the .msg file spells it).
export function ros2msgText(ros2Type) {
  const seen = new Set();
  const expand = (name) => {
    const text = MSGS[name];
    if (text === undefined) throw new Error(`no ROS 2 definition for ${name}`);
    let out = text;
    for (const dep of dependencies(text, name.split("/")[0])) {
      if (seen.has(dep)) continue;
      seen.add(dep);
      out += `\n${"=".repeat(80)}\nMSG: ${dep}\n${expand(dep)}`;
    }
    return out;
  };
  return expand(ros2Type.replace("/msg/", "/"));
}

// ROS 1 type -> ROS 2 type of the topics the writer converts.
export const ROS2_TYPE = Object.fromEntries(
  ["sensor_msgs/PointCloud2", "sensor_msgs/Imu", "sensor_msgs/JointState", "sensor_msgs/NavSatFix",
    "nav_msgs/Odometry", "geometry_msgs/PoseStamped", "geometry_msgs/PoseWithCovarianceStamped",
    "tf2_msgs/TFMessage"].map((t) => [t, t.replace("/", "/msg/")]));
