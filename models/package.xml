<?xml version="1.0"?>
<package format="2">
  <name>drake_handover</name>
  <version>0.1.0</version>
  <description>
    The models of drake_handover: an iiwa14-class arm with a flat pad, the
    table and the hand-over scene's model directives.  Written for this
    project from published facts, so that nothing is downloaded at run time.
  </description>
  <maintainer email="drake_handover@example.com">drake_handover</maintainer>
  <license>BSD-3-Clause</license>
</package>
