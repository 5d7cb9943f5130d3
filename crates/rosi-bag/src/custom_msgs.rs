//! The ROS 2 message types of the bag that rosi-driver does not define: `rosgraph_msgs/Clock`
//! (standard) and the project's own `rosi_msgs/ControllerStatus` and `rosi_msgs/GroundTruth`,
//! whose `.msg` text is their schema in the bag.

use rosi_driver::msg::builtin_interfaces::Time;
use rosi_driver::msg::geometry_msgs::{Pose, Twist};
use rosi_driver::msg::std_msgs::Header;
use rosi_driver::msg::{MsgDefinition, RosMessage};
use serde::{Deserialize, Serialize};

/// `rosgraph_msgs/msg/Clock`: the simulated time of a lock-step tick (what ROS 2 nodes with
/// `use_sim_time` follow).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct RosClock {
    /// The simulated time, from the start of the run.
    pub clock: Time,
}

impl RosMessage for RosClock {
    const DEFINITION: &'static MsgDefinition = &MsgDefinition {
        package: "rosgraph_msgs",
        name: "Clock",
        text: "builtin_interfaces/Time clock\n",
        dependencies: &[Time::DEFINITION],
    };
}

/// `rosi_msgs/msg/ControllerStatus`: the obstacle negotiation state and the loop signals of
/// the controller node (field for field the bus `ControllerStatus`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct RosControllerStatus {
    /// Stamp (the control period's tick time); frame unused.
    pub header: Header,
    /// Negotiation state code (the constants of the `.msg`).
    pub state: u8,
    /// Set point of the controlled lift, m.
    pub reference: f64,
    /// Measured lift, m.
    pub output: f64,
    /// Lift of the controller's model, m.
    pub predicted: f64,
    /// `reference - output`, m.
    pub error: f64,
    /// Commanded flipper speeds, rad/s, module order (1 front-right, 2 rear-right,
    /// 3 front-left, 4 rear-left).
    pub command: [f64; 4],
}

impl RosMessage for RosControllerStatus {
    const DEFINITION: &'static MsgDefinition = &MsgDefinition {
        package: "rosi_msgs",
        name: "ControllerStatus",
        text: "# Obstacle negotiation state and loop signals of the ROSI controller node.\n\
uint8 IDLE=0\nuint8 A=1\nuint8 B=2\nuint8 C=3\nuint8 D=4\nuint8 DONE=5\n\
std_msgs/Header header\n\
uint8 state\n\
# Lift set point, measured lift and model lift, m (NaN where undefined).\n\
float64 reference\nfloat64 output\nfloat64 predicted\n\
# reference - output, m.\n\
float64 error\n\
# Flipper speed commands, rad/s, module order 1 front-right, 2 rear-right, 3 front-left, 4 rear-left.\n\
float64[4] command\n",
        dependencies: &[Header::DEFINITION],
    };
}

/// `rosi_msgs/msg/GroundTruth`: the true pose and velocity of `base_link`, from the simulator.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct RosGroundTruth {
    /// Stamp and the frame of the pose (`world`).
    pub header: Header,
    /// Pose of `base_link` in `world`, m.
    pub pose: Pose,
    /// Velocity of `base_link`, expressed in `base_link`, m/s and rad/s.
    pub twist: Twist,
}

impl RosMessage for RosGroundTruth {
    const DEFINITION: &'static MsgDefinition = &MsgDefinition {
        package: "rosi_msgs",
        name: "GroundTruth",
        text: "# True motion of base_link, published by the ROSI simulator only.\n\
std_msgs/Header header\n\
# Pose of base_link in header.frame_id (world), m.\n\
geometry_msgs/Pose pose\n\
# Velocity of base_link, expressed in base_link, m/s and rad/s.\n\
geometry_msgs/Twist twist\n",
        dependencies: &[Header::DEFINITION, Pose::DEFINITION, Twist::DEFINITION],
    };
}
