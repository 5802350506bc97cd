<?xml version="1.0"?>
<robot name="cup"><link name="l"><inertial><mass value="0.2"/><inertia ixx="1" ixy="0" ixz="0" iyy="1" iyz="0" izz="1"/></inertial><visual><geometry><mesh filename="cup.obj" scale="1 1 1"/></geometry></visual></link></robot>
