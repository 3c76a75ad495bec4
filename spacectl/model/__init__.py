"""The robot as mechanics: the packed kinematic tree (Model/Data), spatial algebra, kinematics, the
dynamics of Eqs. 1-23 (H, C, forward dynamics, momentum), payloads, inverse kinematics and the Robot facade.
"""
