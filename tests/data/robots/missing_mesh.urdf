<?xml version="1.0"?>
<!-- Invalid on purpose: the mesh file does not exist. -->
<robot name="ghost">
  <link name="base"/>
  <link name="shell"><collision><geometry><mesh filename="package://ghost_description/meshes/shell.stl"/></geometry></collision></link>
  <joint name="spin" type="continuous"><parent link="base"/><child link="shell"/><axis xyz="0 0 1"/></joint>
</robot>
