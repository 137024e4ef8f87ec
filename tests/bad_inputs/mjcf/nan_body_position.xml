<mujoco model='m'><worldbody><body name='humerus' pos='nan 0 0'><joint name='j' type='hinge'/><geom size='0.1'/></body></worldbody></mujoco>
