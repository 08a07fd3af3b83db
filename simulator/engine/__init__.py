"""The engine: combustion and cylinder pressure, slider-crank kinematics, crank torque
balance with friction and dynamometer, the rigid-engine crank speed."""
