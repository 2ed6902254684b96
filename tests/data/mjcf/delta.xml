<!-- A Delta robot written as MJCF for ski_pin's tests (hanging: base above,
     platform below). Three arms turn about horizontal axes tangent to the
     base circle (radius 0.2 m, arms 0.3 m, the motors); each carries a
     parallelogram of two rods (0.636396 m, 0.04 m either side of the arm's
     plane) on ball joints at the elbow, connected to the platform (radius
     0.05 m) at their lower ends. The platform is free. At qpos0 the arms
     are level and the platform hangs 0.45 m below the base, every rod at
     45 degrees: the loops are closed there.
     nv = 3 + 6 x 3 + 6 = 27, 18 connect rows: dof 9, the 3 translations and
     each rod's spin about its own axis (6 idle). -->
<mujoco model="delta">
  <compiler angle="radian"/>
  <option gravity="0 0 -9.81"/>
  <default>
    <geom contype="0" conaffinity="0" rgba="0.8 0.5 0.2 1"/>
    <default class="arm">
      <joint type="hinge" axis="0 1 0" range="-1.5 1.5" limited="true"/>
      <geom type="capsule" size="0.02" fromto="0 0 0 0.3 0 0"/>
    </default>
    <default class="rod">
      <joint type="ball"/>
      <geom type="capsule" size="0.008" fromto="0 0 0 0 0 0.6363961030678927" rgba="0.3 0.5 0.8 1"/>
    </default>
  </default>
  <worldbody>
    <body name="arm_1" pos="0.2 0 0" axisangle="0 0 1 0">
      <joint name="motor_1" class="arm"/>
      <inertial pos="0.15 0 0" mass="0.4" diaginertia="2.66666666666667e-05 0.00301333333333333 0.00301333333333333"/>
      <geom class="arm"/>
      <body name="rod_1a" pos="0.3 0.04 0" zaxis="-0.45 0 -0.45">
        <joint name="ball_1a" class="rod"/>
        <inertial pos="0 0 0.31819805153394637" mass="0.1" diaginertia="0.003375 0.003375 3.2e-06"/>
        <geom class="rod"/>
      </body>
      <body name="rod_1b" pos="0.3 -0.04 0" zaxis="-0.45 0 -0.45">
        <joint name="ball_1b" class="rod"/>
        <inertial pos="0 0 0.31819805153394637" mass="0.1" diaginertia="0.003375 0.003375 3.2e-06"/>
        <geom class="rod"/>
      </body>
    </body>
    <body name="arm_2" pos="-0.1 0.17320508075688773 0" axisangle="0 0 1 2.0943951023931953">
      <joint name="motor_2" class="arm"/>
      <inertial pos="0.15 0 0" mass="0.4" diaginertia="2.66666666666667e-05 0.00301333333333333 0.00301333333333333"/>
      <geom class="arm"/>
      <body name="rod_2a" pos="0.3 0.04 0" zaxis="-0.45 0 -0.45">
        <joint name="ball_2a" class="rod"/>
        <inertial pos="0 0 0.31819805153394637" mass="0.1" diaginertia="0.003375 0.003375 3.2e-06"/>
        <geom class="rod"/>
      </body>
      <body name="rod_2b" pos="0.3 -0.04 0" zaxis="-0.45 0 -0.45">
        <joint name="ball_2b" class="rod"/>
        <inertial pos="0 0 0.31819805153394637" mass="0.1" diaginertia="0.003375 0.003375 3.2e-06"/>
        <geom class="rod"/>
      </body>
    </body>
    <body name="arm_3" pos="-0.1 -0.17320508075688773 0" axisangle="0 0 1 4.1887902047863905">
      <joint name="motor_3" class="arm"/>
      <inertial pos="0.15 0 0" mass="0.4" diaginertia="2.66666666666667e-05 0.00301333333333333 0.00301333333333333"/>
      <geom class="arm"/>
      <body name="rod_3a" pos="0.3 0.04 0" zaxis="-0.45 0 -0.45">
        <joint name="ball_3a" class="rod"/>
        <inertial pos="0 0 0.31819805153394637" mass="0.1" diaginertia="0.003375 0.003375 3.2e-06"/>
        <geom class="rod"/>
      </body>
      <body name="rod_3b" pos="0.3 -0.04 0" zaxis="-0.45 0 -0.45">
        <joint name="ball_3b" class="rod"/>
        <inertial pos="0 0 0.31819805153394637" mass="0.1" diaginertia="0.003375 0.003375 3.2e-06"/>
        <geom class="rod"/>
      </body>
    </body>
    <body name="platform" pos="0 0 -0.45">
      <freejoint name="platform_free"/>
      <inertial pos="0 0 -0.02" mass="0.5" diaginertia="0.0004 0.0004 0.0007"/>
      <geom type="cylinder" size="0.06 0.01"/>
    </body>
  </worldbody>
  <equality>
    <connect name="rod_1a_low" body1="rod_1a" body2="platform" anchor="0 0 0.6363961030678927"/>
    <connect name="rod_1b_low" body1="rod_1b" body2="platform" anchor="0 0 0.6363961030678927"/>
    <connect name="rod_2a_low" body1="rod_2a" body2="platform" anchor="0 0 0.6363961030678927"/>
    <connect name="rod_2b_low" body1="rod_2b" body2="platform" anchor="0 0 0.6363961030678927"/>
    <connect name="rod_3a_low" body1="rod_3a" body2="platform" anchor="0 0 0.6363961030678927"/>
    <connect name="rod_3b_low" body1="rod_3b" body2="platform" anchor="0 0 0.6363961030678927"/>
  </equality>
  <actuator>
    <motor name="motor_1" joint="motor_1"/>
    <motor name="motor_2" joint="motor_2"/>
    <motor name="motor_3" joint="motor_3"/>
  </actuator>
</mujoco>
