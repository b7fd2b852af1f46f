<?xml version='1.0' encoding='UTF-8'?>
<body name="human39" format="wombat-body" version="1">
  <segment name="pelvis" joint="root">
    <anchor translation="0 0 0.92"/>
    <axis name="tx" lower="-10" upper="10"/>
    <axis name="ty" lower="-10" upper="10"/>
    <axis name="tz" lower="-2" upper="3"/>
    <axis name="rx" lower="-180" upper="180" circular="true"/>
    <axis name="ry" lower="-90" upper="90"/>
    <axis name="rz" lower="-180" upper="180" circular="true"/>
    <shape type="elliptic_cylinder" r1="0.155" r2="0.105" h="0.2">
      <placement translation="0 0 -0.08"/>
    </shape>
    <point name="pelvis" position="0 0 0"/>
  </segment>
  <segment name="abdomen" parent="pelvis" joint="lumbar">
    <anchor translation="0 0 0.1"/>
    <axis name="rx" lower="-60" upper="30"/>
    <axis name="ry" lower="-35" upper="35"/>
    <shape type="elliptic_cylinder" r1="0.14" r2="0.1" h="0.2"/>
  </segment>
  <segment name="thorax" parent="abdomen" joint="thoracic">
    <anchor translation="0 0 0.2"/>
    <axis name="rz" lower="-45" upper="45"/>
    <shape type="elliptic_cylinder" r1="0.155" r2="0.11" h="0.26"/>
    <point name="thorax" position="0 0 0.26"/>
  </segment>
  <segment name="head" parent="thorax" joint="neck">
    <anchor translation="0 0 0.28"/>
    <axis name="rx" lower="-60" upper="50"/>
    <axis name="rz" lower="-80" upper="80"/>
    <shape type="elliptic_cylinder" r1="0.055" r2="0.055" h="0.08"/>
    <shape type="ellipsoid" a="0.08" b="0.095" c="0.115">
      <placement translation="0 0.01 0.135"/>
    </shape>
    <point name="head" position="0 0 0.135"/>
  </segment>
  <segment name="clavicle_l" parent="thorax">
    <anchor translation="-0.03 0 0.21"/>
    <axis name="ry" lower="-10" upper="30"/>
    <axis name="rz" lower="-20" upper="20"/>
    <shape type="elliptic_cylinder" r1="0.03" r2="0.03" h="0.14">
      <placement translation="-0 0 0" rotation="0 -90 -0"/>
    </shape>
  </segment>
  <segment name="upperarm_l" parent="clavicle_l" joint="shoulder_l">
    <anchor translation="-0.16 0 0"/>
    <axis name="rx" lower="-45" upper="110"/>
    <axis name="ry" lower="-20" upper="110"/>
    <axis name="rz" lower="-45" upper="45"/>
    <shape type="elliptic_cylinder" r1="0.05" r2="0.05" h="0.28">
      <placement translation="-0 0 0" rotation="180 -0 -0"/>
    </shape>
    <point name="shoulder_l" position="0 0 0"/>
  </segment>
  <segment name="forearm_l" parent="upperarm_l" joint="elbow_l">
    <anchor translation="-0 0 -0.3"/>
    <axis name="rx" lower="-5" upper="155"/>
    <shape type="elliptic_cylinder" r1="0.04" r2="0.04" h="0.24">
      <placement translation="-0 0 0" rotation="180 -0 -0"/>
    </shape>
    <point name="elbow_l" position="0 0 0"/>
  </segment>
  <segment name="hand_l" parent="forearm_l" joint="wrist_l">
    <anchor translation="-0 0 -0.26"/>
    <axis name="rx" lower="-30" upper="20"/>
    <axis name="ry" lower="-60" upper="60"/>
    <shape type="box" sx="0.03" sy="0.08" sz="0.18">
      <placement translation="-0 0 -0.09"/>
    </shape>
    <point name="wrist_l" position="0 0 0"/>
  </segment>
  <segment name="clavicle_r" parent="thorax">
    <anchor translation="0.03 0 0.21"/>
    <axis name="ry" lower="-30" upper="10"/>
    <axis name="rz" lower="-20" upper="20"/>
    <shape type="elliptic_cylinder" r1="0.03" r2="0.03" h="0.14">
      <placement translation="0 0 0" rotation="0 90 0"/>
    </shape>
  </segment>
  <segment name="upperarm_r" parent="clavicle_r" joint="shoulder_r">
    <anchor translation="0.16 0 0"/>
    <axis name="rx" lower="-45" upper="110"/>
    <axis name="ry" lower="-110" upper="20"/>
    <axis name="rz" lower="-45" upper="45"/>
    <shape type="elliptic_cylinder" r1="0.05" r2="0.05" h="0.28">
      <placement translation="0 0 0" rotation="180 0 0"/>
    </shape>
    <point name="shoulder_r" position="0 0 0"/>
  </segment>
  <segment name="forearm_r" parent="upperarm_r" joint="elbow_r">
    <anchor translation="0 0 -0.3"/>
    <axis name="rx" lower="-5" upper="155"/>
    <shape type="elliptic_cylinder" r1="0.04" r2="0.04" h="0.24">
      <placement translation="0 0 0" rotation="180 0 0"/>
    </shape>
    <point name="elbow_r" position="0 0 0"/>
  </segment>
  <segment name="hand_r" parent="forearm_r" joint="wrist_r">
    <anchor translation="0 0 -0.26"/>
    <axis name="rx" lower="-30" upper="20"/>
    <axis name="ry" lower="-60" upper="60"/>
    <shape type="box" sx="0.03" sy="0.08" sz="0.18">
      <placement translation="0 0 -0.09"/>
    </shape>
    <point name="wrist_r" position="0 0 0"/>
  </segment>
  <segment name="thigh_l" parent="pelvis" joint="hip_l">
    <anchor translation="-0.085 0 0"/>
    <axis name="rx" lower="-20" upper="125"/>
    <axis name="ry" lower="-25" upper="45"/>
    <axis name="rz" lower="-45" upper="40"/>
    <shape type="elliptic_cylinder" r1="0.075" r2="0.08" h="0.4">
      <placement translation="-0 0 0" rotation="180 -0 -0"/>
    </shape>
    <point name="hip_l" position="0 0 0"/>
  </segment>
  <segment name="shank_l" parent="thigh_l" joint="knee_l">
    <anchor translation="-0 0 -0.42"/>
    <axis name="rx" lower="-125" upper="5"/>
    <shape type="elliptic_cylinder" r1="0.05" r2="0.055" h="0.4">
      <placement translation="-0 0 0" rotation="180 -0 -0"/>
    </shape>
    <point name="knee_l" position="0 0 0"/>
  </segment>
  <segment name="foot_l" parent="shank_l" joint="ankle_l">
    <anchor translation="-0 0 -0.42"/>
    <axis name="rx" lower="-45" upper="25"/>
    <axis name="ry" lower="-20" upper="25"/>
    <shape type="box" sx="0.09" sy="0.25" sz="0.07">
      <placement translation="-0 0.06 -0.045"/>
    </shape>
    <point name="ankle_l" position="0 0 0"/>
  </segment>
  <segment name="thigh_r" parent="pelvis" joint="hip_r">
    <anchor translation="0.085 0 0"/>
    <axis name="rx" lower="-20" upper="125"/>
    <axis name="ry" lower="-45" upper="25"/>
    <axis name="rz" lower="-40" upper="45"/>
    <shape type="elliptic_cylinder" r1="0.075" r2="0.08" h="0.4">
      <placement translation="0 0 0" rotation="180 0 0"/>
    </shape>
    <point name="hip_r" position="0 0 0"/>
  </segment>
  <segment name="shank_r" parent="thigh_r" joint="knee_r">
    <anchor translation="0 0 -0.42"/>
    <axis name="rx" lower="-125" upper="5"/>
    <shape type="elliptic_cylinder" r1="0.05" r2="0.055" h="0.4">
      <placement translation="0 0 0" rotation="180 0 0"/>
    </shape>
    <point name="knee_r" position="0 0 0"/>
  </segment>
  <segment name="foot_r" parent="shank_r" joint="ankle_r">
    <anchor translation="0 0 -0.42"/>
    <axis name="rx" lower="-45" upper="25"/>
    <axis name="ry" lower="-25" upper="20"/>
    <shape type="box" sx="0.09" sy="0.25" sz="0.07">
      <placement translation="0 0.06 -0.045"/>
    </shape>
    <point name="ankle_r" position="0 0 0"/>
  </segment>
</body>
