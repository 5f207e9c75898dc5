#include "envs/manip/robot/mjcf.h"

#include <sstream>

namespace otql::manip {

namespace {

// Sources: "ur5e:N" = OGBench descriptions/universal_robots_ur5e/ur5e.xml line N, "2f85:N" =
// descriptions/robotiq_2f85/2f85.xml line N, "env:N" = envs/manipspace_env.py line N (OGBench
// 1d41409); "†" = measured on OGBench's own files compiled in MuJoCo 2.2.2
// (../shared/manipulation-reference.md §9-10).

// MuJoCo 2.2.2 has autolimits off: every range below is written with limited="true".
// UR5e joints: hinge, armature 0.1, damping 0 (ur5e:9); range ±6.28319, the elbow ±3.1415 (ur5e:9,14).
constexpr const char* kArmJoint = R"(limited="true" armature="0.1")";

// One arm joint with its servo's gains: OGBench's runtime kp (env:213-215: 4500, 4500, 4500, 2000,
// 2000, 500 replace the XML's 2000 / 500; biasprm[1] = −kp) and the XML's kd (biasprm[2]: 400 for
// the three size3 joints, 100 for the wrists, ur5e:10,17; the runtime gainprm[2] write is unused
// by a fixed gain), torque ±150 / ±28 (ur5e:10,17), ctrlrange ±6.2831, the elbow ±3.1415 (ur5e:10,15).
struct ArmJoint {
  const char* name;
  const char* axis;
  double range, ctrl, kp, kd, torque;
};
constexpr ArmJoint kJoints[6] = {
    {"shoulder_pan", "0 0 1", 6.28319, 6.2831, 4500, 400, 150},  // ur5e:69
    {"shoulder_lift", "0 1 0", 6.28319, 6.2831, 4500, 400, 150}, // ur5e:76
    {"elbow", "0 1 0", 3.1415, 3.1415, 4500, 400, 150},          // ur5e:85
    {"wrist_1", "0 1 0", 6.28319, 6.2831, 2000, 100, 28},        // ur5e:94
    {"wrist_2", "0 0 1", 6.28319, 6.2831, 2000, 100, 28},        // ur5e:101
    {"wrist_3", "0 1 0", 6.28319, 6.2831, 500, 100, 28},         // ur5e:110
};

std::string joint_xml(int k) {
  const ArmJoint& j = kJoints[k];
  std::ostringstream x;
  x << "<joint name=\"" << j.name << "\" axis=\"" << j.axis << "\" " << kArmJoint << " range=\"" << -j.range << ' '
    << j.range << "\"/>";
  return x.str();
}

// The arm's body tree (ur5e:64-116). Collision capsules (class collision: group 3 there, visible
// here since there are no visual meshes; contype/conaffinity 1/1, friction 1 0.005 0.0001);
// size = (radius, half-length), quat (1,1,0,0) lays the axis along the body's y.
// `gripper` is inserted at the attachment frame (the massless frame body of env:186-189).
std::string arm_tree(const std::string& gripper) {
  std::ostringstream x;
  x << R"(<body name="ur5e_base" quat="1 0 0 1" childclass="ur5e">
  <inertial mass="4" pos="0 0 0" diaginertia="0.00443333156 0.00443333156 0.0072"/>
  <geom name="ur5e_base" type="cylinder" size="0.06 0.04" pos="0 0 0.04" contype="0" conaffinity="0" material="ur5e_dark"/>
  <body name="shoulder_link" pos="0 0 0.163">
    <inertial mass="3.7" pos="0 0 0" diaginertia="0.0102675 0.0102675 0.00666"/>
    )" << joint_xml(0) << R"(
    <geom type="capsule" size="0.06 0.06" pos="0 0 -0.04" material="ur5e_blue"/>
    <body name="upper_arm_link" pos="0 0.138 0" quat="1 0 1 0">
      <inertial mass="8.393" pos="0 0 0.2125" diaginertia="0.133886 0.133886 0.0151074"/>
      )" << joint_xml(1) << R"(
      <geom type="capsule" size="0.06 0.06" pos="0 -0.04 0" quat="1 1 0 0" material="ur5e_blue"/>
      <geom type="capsule" size="0.05 0.2" pos="0 0 0.2" material="ur5e_link"/>
      <body name="forearm_link" pos="0 -0.131 0.425">
        <inertial mass="2.275" pos="0 0 0.196" diaginertia="0.0311796 0.0311796 0.004095"/>
        )" << joint_xml(2) << R"(
        <geom type="capsule" size="0.055 0.06" pos="0 0.08 0" quat="1 1 0 0" material="ur5e_blue"/>
        <geom type="capsule" size="0.038 0.19" pos="0 0 0.2" material="ur5e_link"/>
        <body name="wrist_1_link" pos="0 0 0.392" quat="1 0 1 0">
          <inertial mass="1.219" pos="0 0.127 0" diaginertia="0.0025599 0.0025599 0.0021942"/>
          )" << joint_xml(3) << R"(
          <geom type="capsule" size="0.04 0.07" pos="0 0.05 0" quat="1 1 0 0" material="ur5e_blue"/>
          <body name="wrist_2_link" pos="0 0.127 0">
            <inertial mass="1.219" pos="0 0 0.1" diaginertia="0.0025599 0.0025599 0.0021942"/>
            )" << joint_xml(4) << R"(
            <geom type="capsule" size="0.04 0.06" pos="0 0 0.04" material="ur5e_blue"/>
            <geom type="capsule" size="0.04 0.04" pos="0 0.02 0.1" quat="1 1 0 0" material="ur5e_blue"/>
            <body name="wrist_3_link" pos="0 0 0.1">
              <inertial mass="0.1889" pos="0 0.0771683 0" quat="1 0 0 1" diaginertia="0.000132134 9.90863e-05 9.90863e-05"/>
              )" << joint_xml(5) << R"(
              <geom type="cylinder" size="0.04 0.02" pos="0 0.08 0" quat="1 1 0 0" material="ur5e_link"/>
              <site name="attachment_site" pos="0 0.1 0" quat="-1 1 0 0" size="0.002" group="4"/>
)" << gripper
    << R"(            </body>
          </body>
        </body>
      </body>
    </body>
  </body>
</body>
)";
  return x.str();
}

// One side of the 2F-85's four-bar linkage (2f85:70-104 right, :109-142 left: the left is the
// right with the driver's and spring link's y negated and a half turn about z). Inertials are
// OGBench's; collision stand-ins for the link meshes are boxes of each STL's bounding box
// (centre / half-extent in the body frame, †), in their own contype bit (4) so that the boxes,
// which overlap where the meshes do not, never touch each other (deviation; the meshes' own
// contacts are only the ones 2f85:151-158 excludes). The pads are OGBench's two boxes each.
std::string finger_xml(const char* side, double sign) {
  const std::string s(side);
  const char* quat = sign > 0 ? "1 0 0 0" : "0 0 0 1";
  std::ostringstream x;
  x << R"(          <body name=")" << s << R"(_driver" pos="0 )" << sign * 0.0306011 << R"( 0.054904" quat=")" << quat << R"(">
            <inertial mass="0.00899563" pos="0 0.0177547 0.00107314" quat="0.681301 0.732003 0 0" diaginertia="1.72352e-06 1.60906e-06 3.22006e-07"/>
            <joint name=")" << s << R"(_driver_joint" class="gripper_driver"/>
            <geom class="gripper_link" pos="0 0.0156 0.0014" size="0.012 0.0231 0.0115"/>
            <body name=")" << s << R"(_coupler" pos="0 0.0315 -0.0041">
              <inertial mass="0.0140974" pos="0 0.00301209 0.0232175" quat="0.705636 -0.0455904 0.0455904 0.705636" diaginertia="4.16206e-06 3.52216e-06 8.88131e-07"/>
              <joint name=")" << s << R"(_coupler_joint" class="gripper_coupler"/>
              <geom class="gripper_link" pos="0 0.0031 0.0236" size="0.0135 0.0091 0.0296"/>
            </body>
          </body>
          <body name=")" << s << R"(_spring_link" pos="0 )" << sign * 0.0132 << R"( 0.0609" quat=")" << quat << R"(">
            <inertial mass="0.0221642" pos="0 0.0181624 0.0212658" quat="0.663403 -0.244737 0.244737 0.663403" diaginertia="8.96853e-06 6.71733e-06 2.63931e-06"/>
            <joint name=")" << s << R"(_spring_link_joint" class="gripper_spring"/>
            <geom class="gripper_link" pos="0 0.0186 0.0217" size="0.0195 0.0245 0.0277"/>
            <body name=")" << s << R"(_follower" pos="0 0.055 0.0375">
              <inertial mass="0.0125222" pos="0 -0.011046 0.0124786" quat="1 0.1664 0 0" diaginertia="2.67415e-06 2.4559e-06 6.02031e-07"/>
              <joint name=")" << s << R"(_follower_joint" class="gripper_follower"/>
              <geom class="gripper_link" pos="0 -0.009 0.0193" size="0.0075 0.0149 0.0253"/>
              <body name=")" << s << R"(_pad" pos="0 -0.0189 0.01352">
                <inertial mass="0.0035" pos="0 -0.0025 0.0185" quat="1 0 0 1" diaginertia="4.73958e-07 3.64583e-07 1.23958e-07"/>
                <geom name=")" << s << R"(_pad1" class="gripper_pad" pos="0 -0.0026 0.028125" friction="0.7 0.005 0.0001"/>
                <geom name=")" << s << R"(_pad2" class="gripper_pad" pos="0 -0.0026 0.009375" friction="0.6 0.005 0.0001"/>
                <body name=")" << s << R"(_silicone_pad">
                  <inertial mass="0.00129267" pos="0 -0.0058 0.0185" diaginertia="1.99e-07 1.48e-07 5.14e-08"/>
                </body>
              </body>
            </body>
          </body>
)";
  return x.str();
}

// The gripper (2f85:59-143) in the attachment frame: base_mount, then base turned −90° about z,
// the pinch site 0.145 along the base's z (2f85:60,63,68).
std::string gripper_xml() {
  std::ostringstream x;
  x << R"(              <body name="gripper_frame" pos="0 0.1 0" quat="-1 1 0 0">
      <body name="base_mount" pos="0 0 0.007" childclass="gripper">
        <inertial mass="0.0958352" pos="0 0 0" diaginertia="6.54e-05 3.42e-05 3.33e-05"/>
        <geom class="gripper_link" size="0.0375 0.0375 0.007"/>
        <body name="gripper_base" pos="0 0 0.0038" quat="1 0 0 -1">
          <inertial mass="0.777441" pos="0 -2.70394e-05 0.0354675" quat="1 -0.00152849 0 0" diaginertia="0.000260285 0.000225381 0.000152708"/>
          <geom class="gripper_link" pos="0 0 0.043" size="0.0375 0.0424 0.047"/>
          <site name="pinch" pos="0 0 0.145" size="0.005" rgba="0.9 0.9 0.9 1" group="5"/>
          <camera name="wrist" pos="0 -0.06 0.04" xyaxes="1 0 0 0 -0.966 0.259" fovy="70"/>
)" << finger_xml("right", 1.0)
    << finger_xml("left", -1.0) << R"(        </body>
      </body>
    </body>
)";
  return x.str();
}

// Defaults of the two robots' classes. Arm: 2F-85 and UR5e default geoms (friction 1 0.005 0.0001,
// condim 3); gripper joints about local x (2f85:28) with each class's range, armature, damping,
// stiffness and limit softness (2f85:29-40); pads: OGBench's pad boxes (2f85:47-53): half size
// (0.011, 0.004, 0.009375), massless, priority 1, solref 0.004 1, solimp 0.95 0.99 0.001.
constexpr const char* kRobotDefaults = R"(    <default class="ur5e">
      <geom contype="1" conaffinity="1" group="0"/>
    </default>
    <default class="gripper">
      <joint axis="1 0 0" limited="true"/>
      <default class="gripper_driver"><joint range="0 0.8" armature="0.005" damping="0.1" solimplimit="0.95 0.99 0.001" solreflimit="0.005 1"/></default>
      <default class="gripper_follower"><joint range="-0.872664 0.872664" armature="0.001" pos="0 -0.018 0.0065" solimplimit="0.95 0.99 0.001" solreflimit="0.005 1"/></default>
      <default class="gripper_spring"><joint range="-0.29670597283 0.8" armature="0.001" stiffness="0.05" springref="2.62" damping="0.00125"/></default>
      <default class="gripper_coupler"><joint range="-1.57 0" armature="0.001" solimplimit="0.95 0.99 0.001" solreflimit="0.005 1"/></default>
      <default class="gripper_link"><geom type="box" contype="4" conaffinity="1" material="gripper_black"/></default>
      <default class="gripper_pad"><geom type="box" size="0.011 0.004 0.009375" mass="0" priority="1" solref="0.004 1" solimp="0.95 0.99 0.001" contype="1" conaffinity="1" material="gripper_pad"/></default>
    </default>
)";

// OGBench's materials (ur5e:37-40, 2f85:7-11), as flat colours.
constexpr const char* kRobotMaterials = R"(    <material name="ur5e_dark" rgba="0.033 0.033 0.033 1"/>
    <material name="ur5e_blue" rgba="0.6 0.72 0.94 1"/>
    <material name="ur5e_link" rgba="0.82 0.82 0.82 1"/>
    <material name="gripper_black" rgba="0.149 0.149 0.149 1"/>
    <material name="gripper_pad" rgba="0.5 0.5 0.5 1"/>
)";

// The coupling (2f85:160-190): contacts excluded inside the linkage, the split tendon, the
// closed four-bar loops and the driver-driver equality, the one tendon actuator.
constexpr const char* kGripperSections = R"(  <contact>
    <exclude body1="gripper_base" body2="left_driver"/>
    <exclude body1="gripper_base" body2="right_driver"/>
    <exclude body1="gripper_base" body2="left_spring_link"/>
    <exclude body1="gripper_base" body2="right_spring_link"/>
    <exclude body1="right_coupler" body2="right_follower"/>
    <exclude body1="left_coupler" body2="left_follower"/>
  </contact>
  <tendon>
    <fixed name="split">
      <joint joint="right_driver_joint" coef="0.5"/>
      <joint joint="left_driver_joint" coef="0.5"/>
    </fixed>
  </tendon>
  <equality>
    <connect anchor="0 0 0" body1="right_follower" body2="right_coupler" solimp="0.95 0.99 0.001" solref="0.005 1"/>
    <connect anchor="0 0 0" body1="left_follower" body2="left_coupler" solimp="0.95 0.99 0.001" solref="0.005 1"/>
    <joint joint1="right_driver_joint" joint2="left_driver_joint" polycoef="0 1 0 0 0" solimp="0.95 0.99 0.001" solref="0.005 1"/>
  </equality>
)";

// Arm servos (see kJoints) and the gripper's tendon actuator (2f85:188-190): F = 0.3137255·ctrl −
// 100·L − 10·L̇, ctrl 0-255, |F| ≤ 5.
std::string actuators_xml(bool gripper) {
  std::ostringstream x;
  x << "  <actuator>\n";
  for (const ArmJoint& j : kJoints)
    x << "    <general name=\"" << j.name << "\" joint=\"" << j.name << "\" gaintype=\"fixed\" biastype=\"affine\" gainprm=\""
      << j.kp << "\" biasprm=\"0 " << -j.kp << ' ' << -j.kd << "\" ctrllimited=\"true\" ctrlrange=\"" << -j.ctrl << ' ' << j.ctrl
      << "\" forcelimited=\"true\" forcerange=\"" << -j.torque << ' ' << j.torque << "\"/>\n";
  if (gripper)
    x << R"(    <general name="fingers_actuator" tendon="split" gaintype="fixed" biastype="affine" gainprm="0.3137255" biasprm="0 -100 -10" ctrllimited="true" ctrlrange="0 255" forcelimited="true" forcerange="-5 5"/>
)";
  x << "  </actuator>\n";
  return x.str();
}

}  // namespace

std::string scene_mjcf(const SceneXml& p) {
  std::ostringstream x;
  // Integrator: OGBench's ur5e.xml asks for implicitfast (MuJoCo ≥ 2.3.3); 2.2.2's nearest is
  // implicit, which settles the servos with OGBench's gains (Euler keeps a steady wrist
  // oscillation, †). cone elliptic, impratio 10: 2f85:4.
  x << R"(<mujoco model="otql-manip">
  <compiler angle="radian"/>
  <option timestep=")"
    << p.physics_dt << R"(" integrator="implicit" cone="elliptic" impratio="10" noslip_iterations=")" << p.noslip_iterations
    << R"("/>
  <visual><global offwidth="512" offheight="512"/><quality shadowsize="1024"/></visual>
  <default>
    <geom condim="3" friction="1 0.005 0.0001"/>
)" << kRobotDefaults
    << R"(    <default class="wall"><geom type="box" contype="0" conaffinity="2" group="3" rgba="0 0 0 0"/></default>
  </default>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.82 0.8 0.76" rgb2="0.72 0.7 0.66" width="256" height="256"/>
    <material name="table" texture="grid" texrepeat="8 8"/>
)" << kRobotMaterials
    << p.assets << R"(  </asset>
  <worldbody>
    <light pos="0.4 0 1.5" dir="0 0 -1" directional="true" diffuse="0.7 0.7 0.7"/>
    <geom name="table" type="plane" size="1.5 1.5 0.05" material="table" contype="1" conaffinity="1"/>
    <camera name="front" pos="1.053 -0.014 0.639" xyaxes="0 1 0 -0.628 0.001 0.778"/>
    <!-- Invisible walls that only objects touch (OGBench: contype 0 / conaffinity 2). -->
    <geom class="wall" name="wall_x0" pos="0.22 0 0.1" size="0.003 0.38 0.2"/>
    <geom class="wall" name="wall_x1" pos="0.63 0 0.1" size="0.003 0.38 0.2"/>
    <geom class="wall" name="wall_y0" pos="0.425 -0.38 0.1" size="0.205 0.003 0.2"/>
    <geom class="wall" name="wall_y1" pos="0.425 0.38 0.1" size="0.205 0.003 0.2"/>
)" << arm_tree(gripper_xml())
    << p.objects << "  </worldbody>\n"
    << kGripperSections << actuators_xml(true) << p.extra << "</mujoco>\n";
  return x.str();
}

std::string arm_mjcf() {
  std::ostringstream x;
  x << R"(<mujoco model="otql-ur5e-ik">
  <compiler angle="radian"/>
  <default>
)" << kRobotDefaults
    << R"(  </default>
  <asset>
)" << kRobotMaterials
    << R"(  </asset>
  <worldbody>
)" << arm_tree("")
    << "  </worldbody>\n</mujoco>\n";
  return x.str();
}

}  // namespace otql::manip
