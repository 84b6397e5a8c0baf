<mujoco>
  <body name="hand" pos="0 0 0.1" euler="0 0 45">
    <geom type="cylinder" size="0.03 0.02"/>
    <body name="left_finger" pos="0 0.02 0.05" childclass="finger">
      <joint name="left_slide"/>
      <geom/>
    </body>
    <body name="right_finger" pos="0 -0.02 0.05" euler="0 0 180" childclass="finger">
      <joint name="right_slide"/>
      <geom/>
    </body>
  </body>
</mujoco>
