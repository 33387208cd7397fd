//! Port constructors compiled once, here, for every message type of the contract.
//!
//! Opening an iceoryx2 or ROS 2 port instantiates a large amount of generic code per message
//! type (iceoryx2's service and port builders, RustDDS's writers and readers, the CDR
//! serializer). Left generic, every crate that opens a port compiled all of it again for each
//! type it uses, in its library, its binary and its test executable alike (the node binaries
//! took 30–60 s each). [`PortMessage`] is implemented for each type of
//! [`fracsim_msgs::for_each_message_type`] by non-generic functions, so that code is compiled
//! in this crate only; [`crate::ports::PortOpener`] opens ports through it and hands out boxed
//! ports used through their vtables.

use fracsim_msgs::Message;

use crate::iox::IoxNode;
use crate::ros2::Ros2Node;
use crate::{Publisher, Subscriber, TransportError};

/// A message type of the contract whose iceoryx2 and ROS 2 port constructors are compiled in
/// fracsim-transport (see the module docs). Implemented for every type of
/// [`fracsim_msgs::for_each_message_type`], and only for those.
pub trait PortMessage: Message {
    /// [`IoxNode::publisher`] for this type, boxed.
    fn iox_publisher(node: &IoxNode, topic: &str) -> Result<Box<dyn Publisher<Self>>, TransportError>;
    /// [`IoxNode::subscriber`] for this type, boxed.
    fn iox_subscriber(node: &IoxNode, topic: &str) -> Result<Box<dyn Subscriber<Self>>, TransportError>;
    /// A ROS 2 publisher of this type on `topic`, with the QoS DESIGN §6 gives it.
    fn ros2_publisher(node: &Ros2Node, topic: &str) -> Result<Box<dyn Publisher<Self>>, TransportError>;
    /// A ROS 2 subscriber of this type on `topic`, with the QoS DESIGN §6 gives it.
    fn ros2_subscriber(node: &Ros2Node, topic: &str) -> Result<Box<dyn Subscriber<Self>>, TransportError>;
}

macro_rules! impl_port_message {
    ($($t:ty),*) => {
        $(
            impl PortMessage for $t {
                fn iox_publisher(node: &IoxNode, topic: &str) -> Result<Box<dyn Publisher<Self>>, TransportError> {
                    Ok(Box::new(node.publisher::<Self>(topic)?))
                }
                fn iox_subscriber(node: &IoxNode, topic: &str) -> Result<Box<dyn Subscriber<Self>>, TransportError> {
                    Ok(Box::new(node.subscriber::<Self>(topic)?))
                }
                fn ros2_publisher(node: &Ros2Node, topic: &str) -> Result<Box<dyn Publisher<Self>>, TransportError> {
                    node.boxed_publisher::<Self>(topic)
                }
                fn ros2_subscriber(node: &Ros2Node, topic: &str) -> Result<Box<dyn Subscriber<Self>>, TransportError> {
                    node.boxed_subscriber::<Self>(topic)
                }
            }
        )*
    };
}

fracsim_msgs::for_each_message_type!(impl_port_message);
