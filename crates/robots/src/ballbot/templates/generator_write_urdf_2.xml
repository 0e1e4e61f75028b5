  <joint name="{}" type="continuous">
    <parent link="{BODY}"/>
    <child link="{}"/>
    <origin xyz="{}" rpy="{}"/>
    <axis xyz="1 0 0"/>
    <dynamics damping="0" friction="0"/>
  </joint>