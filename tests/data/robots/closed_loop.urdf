<?xml version="1.0"?>
<!-- Invalid on purpose: link "d" is the child of two joints (a four-bar loop). -->
<robot name="four_bar">
  <link name="a"/><link name="b"/><link name="c"/><link name="d"/>
  <joint name="ab" type="continuous"><parent link="a"/><child link="b"/><axis xyz="0 0 1"/></joint>
  <joint name="ac" type="continuous"><parent link="a"/><child link="c"/><axis xyz="0 0 1"/></joint>
  <joint name="bd" type="continuous"><parent link="b"/><child link="d"/><axis xyz="0 0 1"/></joint>
  <joint name="cd" type="continuous"><parent link="c"/><child link="d"/><axis xyz="0 0 1"/></joint>
</robot>
