<!-- rviz with the bundled view: background and object meshes, /fiv/markers/*, /fiv/points,
     /fiv/composite/image; fixed frame stereo_left_optical.
       roslaunch fluid_in_video rviz.launch [config:=/abs/other.rviz] -->
<launch>
  <arg name="config" default="$(find fluid_in_video)/config/fiv.rviz"/>
  <arg name="required" default="false"/>
  <node pkg="rviz" type="rviz" name="fiv_rviz" args="-d $(arg config)" required="$(arg required)" output="log"/>
</launch>
