<mujoco>
  <default>
    <joint armature="0.01" damping="0.1"/>
    <geom density="800"/>
    <default class="arm">
      <joint frictionloss="0.2" axis="0 0 1"/>
      <geom rgba="0.8 0.8 0.8 1"/>
      <default class="stiff">
        <joint damping="0.5" armature="0.05"/>
      </default>
    </default>
    <default class="finger">
      <joint type="slide" axis="0 1 0" damping="1"/>
      <geom type="box" size="0.01 0.01 0.03"/>
    </default>
  </default>
</mujoco>
