"""The Justin-like upper body: its URDF, robot.toml and the script that writes the URDF."""
