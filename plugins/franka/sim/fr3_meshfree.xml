<!--
  A mesh-free FR3 for franka-sim's MuJoCo backend: the kinematic chain, joint
  limits, link masses and inertias, and joint damping, armature and friction
  of MuJoCo Menagerie's `franka_fr3_v2/fr3v2.xml` (Copyright Google DeepMind,
  Apache License 2.0, https://github.com/google-deepmind/mujoco_menagerie),
  with every mesh geom left out so that the model loads offline with nothing
  to fetch. Without `*_collision` geoms franka-sim switches its self-collision
  reflex off; mmt's tests do not need it. Body and joint names keep the
  `fr3v2_` prefix franka-sim looks for.
-->
<mujoco model="fr3v2_meshfree">
  <compiler angle="radian"/>
  <default>
    <default class="fr3v2">
      <joint damping="0.003" armature="0.195" frictionloss="0.2"/>
    </default>
  </default>
  <worldbody>
    <body name="base" childclass="fr3v2">
      <body name="fr3v2_link0">
        <inertial pos="-0.0172 0.0004 0.0745" quat="0.661377 -0.250161 -0.250161 0.661377"
          mass="3.85" diaginertia="0.0115 0.0107656 0.00673444"/>
        <body name="fr3v2_link1" pos="0 0 0.333">
          <inertial pos="-0.00458 0.027016 -0.0618" quat="0.989811 0.110789 0.00992127 0.0888923"
            mass="2.4377" diaginertia="0.0233003 0.0222611 0.00463865"/>
          <joint name="fr3v2_joint1" axis="0 0 1" range="-2.9007 2.9007" actuatorfrcrange="-87 87"/>
          <body name="fr3v2_link2" quat="0.707107 -0.707107 0 0">
            <inertial pos="-0.003473 -0.168509 -0.010479" quat="0.644329 0.758803 -0.0323054 0.0895283"
              mass="2.2375" diaginertia="0.0192001 0.0173406 0.0052593"/>
            <joint name="fr3v2_joint2" axis="0 0 1" range="-1.8361 1.8361" actuatorfrcrange="-87 87"/>
            <body name="fr3v2_link3" pos="0 -0.316 0" quat="0.707107 0.707107 0 0">
              <inertial pos="0.092968 0.01801 0.033533" quat="0.877348 -0.0280595 -0.265819 0.398514"
                mass="2.18579" diaginertia="0.0146052 0.0104212 0.00447362"/>
              <joint name="fr3v2_joint3" axis="0 0 1" range="-2.9007 2.9007" actuatorfrcrange="-87 87"/>
              <body name="fr3v2_link4" pos="0.0825 0 0" quat="0.707107 0.707107 0 0">
                <inertial pos="-0.068745 0.092947 0.011195" quat="0.725019 0.567552 -0.379628 -0.0900828"
                  mass="2.17587" diaginertia="0.0126388 0.00973606 0.00442618"/>
                <joint name="fr3v2_joint4" axis="0 0 1" range="-3.0770 -0.1169" actuatorfrcrange="-87 87"/>
                <body name="fr3v2_link5" pos="-0.0825 0.384 0" quat="0.707107 -0.707107 0 0">
                  <inertial pos="-0.004197 0.010257 -0.058103" quat="0.993747 -0.0901363 0.0101557 0.0651102"
                    mass="2.17482" diaginertia="0.0318998 0.0305191 0.0038801"/>
                  <joint name="fr3v2_joint5" axis="0 0 1" range="-2.8763 2.8763" actuatorfrcrange="-12 12"/>
                  <body name="fr3v2_link6" quat="0.707107 0.707107 0 0">
                    <inertial pos="0.070958 -0.014137 -0.035324" quat="-0.141552 0.574736 0.130817 0.795317"
                      mass="1.56762" diaginertia="0.0047496 0.0041461 0.0024043"/>
                    <joint name="fr3v2_joint6" axis="0 0 1" range="0.4398 4.6216" actuatorfrcrange="-12 12"/>
                    <body name="fr3v2_link7" pos="0.088 0 0" quat="0.707107 0.707107 0 0">
                      <inertial pos="0.008204 0.001156 0.061016" quat="0.70836 0.00347393 0.0424735 0.704564"
                        mass="0.682876" diaginertia="0.00110022 0.000899844 0.000699938"/>
                      <joint name="fr3v2_joint7" axis="0 0 1" range="-3.0508 3.0508" actuatorfrcrange="-12 12"/>
                      <body name="fr3v2_link8" pos="0 0 0.107"/>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <keyframe>
    <key name="home" qpos="0 0 0 -1.57079 0 1.57079 -0.7853"/>
  </keyframe>
</mujoco>
