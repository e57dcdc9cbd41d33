"""What a compiled controller carries to the robot: plain Python, no compile-time dependencies."""
