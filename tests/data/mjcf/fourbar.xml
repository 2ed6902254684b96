<!-- A planar crank-rocker four-bar written as MJCF for ski_pin's tests.
     Two top-level bodies: the crank (carrying the coupler) and the rocker,
     closed by a connect equality given by body1/body2/anchor. Links along
     their local x, hinges about y; lengths crank 0.3, coupler 1.0, rocker
     0.8, ground 1.0 m. At qpos0 the crank lies along +x and the coupler and
     rocker meet at (0.907143, 0, 0.794593): the loop is closed there, as
     MuJoCo's connect with an anchor expects (it puts body2's point where
     body1's anchor is at qpos0). -->
<mujoco model="fourbar">
  <compiler angle="radian"/>
  <option gravity="0 0 -9.81"/>
  <default>
    <joint type="hinge" axis="0 1 0" range="-6.3 6.3" limited="true"/>
    <geom type="capsule" size="0.02" rgba="0.3 0.5 0.8 1" contype="0" conaffinity="0"/>
  </default>
  <worldbody>
    <body name="crank">
      <joint name="crank_joint"/>
      <inertial pos="0.15 0 0" mass="1.0" diaginertia="0.0000666666666666667 0.00753333333333333 0.00753333333333333"/>
      <geom fromto="0 0 0 0.3 0 0"/>
      <body name="coupler" pos="0.3 0 0" axisangle="0 1 0 -0.9183364294768194">
        <joint name="coupler_joint"/>
        <inertial pos="0.5 0 0" mass="1.0" diaginertia="0.0000666666666666667 0.0833666666666667 0.0833666666666667"/>
        <geom fromto="0 0 0 1.0 0 0"/>
      </body>
    </body>
    <body name="rocker" pos="1.0 0 0" axisangle="0 1 0 -1.6871299784680975">
      <joint name="rocker_joint"/>
      <inertial pos="0.4 0 0" mass="1.0" diaginertia="0.0000666666666666667 0.0533666666666667 0.0533666666666667"/>
      <geom fromto="0 0 0 0.8 0 0"/>
    </body>
  </worldbody>
  <equality>
    <connect name="coupler_rocker" body1="coupler" body2="rocker" anchor="1.0 0 0"/>
  </equality>
  <actuator>
    <motor name="crank_motor" joint="crank_joint"/>
  </actuator>
</mujoco>
