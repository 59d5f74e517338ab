<?xml version="1.0"?>
<!-- Invalid for planning on purpose: a floating joint. -->
<robot name="floater">
  <link name="world"/><link name="body"/>
  <joint name="free_flyer" type="floating"><parent link="world"/><child link="body"/></joint>
</robot>
