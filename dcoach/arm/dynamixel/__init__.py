"""Dynamixel Protocol 2.0 servos: the packet codec, the arm driver (through ROBOTIS's
dynamixel-sdk) and an emulator of a servo chain that moves the MuJoCo arm."""
