<?xml version="1.0"?>
<robot xmlns:xacro="http://www.ros.org/wiki/xacro">
  <!-- One link with its inertial from the physical parameters. -->
  <xacro:macro name="acme_link" params="prefix name params">
    <link name="${prefix}${name}">
      <inertial>
        <origin xyz="${params['com'][0]} ${params['com'][1]} ${params['com'][2]}" rpy="0 0 0"/>
        <mass value="${params['mass']}"/>
        <inertia ixx="${params['inertia'][0]}" iyy="${params['inertia'][1]}" izz="${params['inertia'][2]}"
                 ixy="0" ixz="0" iyz="0"/>
      </inertial>
      <visual>
        <geometry><mesh filename="package://acme_arm_description/meshes/visual/${name}.dae"/></geometry>
      </visual>
    </link>
  </xacro:macro>

  <xacro:macro name="acme_joint" params="prefix name params">
    <joint name="${prefix}${name}" type="revolute">
      <parent link="${prefix}${params['parent']}"/>
      <child link="${prefix}${params['child']}"/>
      <origin xyz="${params['xyz']}" rpy="0 0 0"/>
      <axis xyz="${params['axis']}"/>
      <limit lower="${params['lower']}" upper="${params['upper']}"
             effort="${params['effort']}" velocity="${params['velocity']}"/>
    </joint>
  </xacro:macro>

  <!-- The arm: links and joints from the YAML files of arm_type, tool0 on the flange. -->
  <xacro:macro name="acme_arm" params="prefix arm_type">
    <xacro:property name="config" value="$(find acme_arm_description)/config/${arm_type}"/>
    <xacro:property name="physical" value="${xacro.load_yaml(config + '/physical_parameters.yaml')}"/>
    <xacro:property name="limits" value="${xacro.load_yaml(config + '/joint_limits.yaml')}"/>
    <xacro:property name="link_names" value="${['base_link'] + ['link_%d' % i for i in python.range(1, 7)]}"/>
    <xacro:macro name="links" params="names">
      <xacro:if value="${names}">
        <xacro:acme_link prefix="${prefix}" name="${names[0]}" params="${physical['links'][names[0]]}"/>
        <xacro:links names="${names[1:]}"/>
      </xacro:if>
    </xacro:macro>
    <xacro:links names="${link_names}"/>
    <xacro:macro name="joints" params="index">
      <xacro:if value="${index &lt;= 6}">
        <xacro:acme_joint prefix="${prefix}" name="joint_${index}" params="${limits['joints']['joint_%d' % index]}"/>
        <xacro:joints index="${index + 1}"/>
      </xacro:if>
    </xacro:macro>
    <xacro:joints index="1"/>
    <link name="${prefix}tool0"/>
    <joint name="${prefix}joint_tool0" type="fixed">
      <parent link="${prefix}link_6"/>
      <child link="${prefix}tool0"/>
      <origin xyz="0 0.08 0" rpy="-1.57079633 0 0"/>
    </joint>
  </xacro:macro>
</robot>
