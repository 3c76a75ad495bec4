"""The robot as mechanics: its plain description (bodies, joints, inertias; no file format), the packed
kinematic tree (Model/Data), spatial algebra, kinematics, the dynamics of Eqs. 1-23 (H by the CRBA, C by the
RNEA, forward dynamics, momentum), payloads, inverse kinematics and the Robot facade.
"""
