  <joint name="{name}" type="continuous">
    <parent link="{}"/>
    <child link="{name}"/>
    <origin xyz="{}" rpy="0 0 0"/>
    <axis xyz="{}"/>
    <dynamics damping="0" friction="0"/>
  </joint>