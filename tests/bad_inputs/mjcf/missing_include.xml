<mujoco model='m'><include file='no_such_file.xml'/><worldbody><body name='humerus' pos='0 0 0'><joint name='j' type='hinge'/><geom size='0.1'/></body></worldbody></mujoco>
