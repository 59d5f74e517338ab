<?xml version="1.0"?>
<!-- Invalid on purpose: the link element on line 6 is never closed. -->
<robot name="broken">
  <link name="a"/>
  <link name="b">
    <collision><geometry><sphere radius="0.1"/></geometry></collision>
  <joint name="ab" type="fixed"><parent link="a"/><child link="b"/></joint>
</robot>
