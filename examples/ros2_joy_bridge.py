"""adr's OSC stream -> ROS 2 sensor_msgs/Joy on /joy.

    adr drive --map map.npz --output osc://ROBOT:9000      # on the computer with the joystick
    python3 ros2_joy_bridge.py --ros-args -p port:=9000    # on the robot, in a ROS 2 shell

Axes follow the ROS joy node: +axes[0] is stick LEFT, +axes[1] forward, +axes[2] twist
counter-clockwise, so this bridge and `joy_node` reading adr's virtual joystick publish the same.
Like joy_node it repeats the last message at 20 Hz, and it publishes neutral when adr goes quiet
for `timeout` seconds. Standalone (no adr import): the robot needs only rclpy.
"""

import socket
import struct
import threading

import rclpy
from rclpy.node import Node
from sensor_msgs.msg import Joy

HEADER = b"/adr/joy\0\0\0\0,fffid\0\0"  # OSC address and type tags: x y z (float32) seq t
ARGS = struct.Struct(">fffid")


class AdrJoyBridge(Node):
    def __init__(self):
        super().__init__("adr_joy_bridge")
        port = self.declare_parameter("port", 9000).value
        self.timeout = self.declare_parameter("timeout", 0.25).value
        self.pub = self.create_publisher(Joy, "joy", 10)
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1 << 20)
        self.sock.bind(("0.0.0.0", port))
        self.axes, self.last = [0.0, 0.0, 0.0], None
        self.lock = threading.Lock()
        threading.Thread(target=self.receive, daemon=True).start()
        self.create_timer(1.0 / 20.0, self.autorepeat)

    def publish(self):
        msg = Joy()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.header.frame_id = "adr"
        msg.axes = list(self.axes)
        self.pub.publish(msg)

    def receive(self):
        while rclpy.ok():
            data = self.sock.recv(64)
            if len(data) != len(HEADER) + ARGS.size or not data.startswith(HEADER):
                continue  # not an /adr/joy message
            x, y, z, _seq, _t = ARGS.unpack_from(data, len(HEADER))
            with self.lock:
                self.axes, self.last = [-x, y, -z], self.get_clock().now()
                self.publish()

    def autorepeat(self):
        with self.lock:
            if self.last is None:
                return
            if (self.get_clock().now() - self.last).nanoseconds > self.timeout * 1e9:
                self.axes = [0.0, 0.0, 0.0]  # adr stopped sending: neutral, never a stale command
            self.publish()


def main():
    rclpy.init()
    rclpy.spin(AdrJoyBridge())


if __name__ == "__main__":
    main()
