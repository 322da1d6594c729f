"""Registering the camera at a known configuration ("zeroing").

Nobody knows where a chamber camera sits to a few micrometres, and the mapping's own bias along
the line of sight (the camera's true response against its calibration, its blur: +10 to +20 um
in the reference set-up) looks, from the mapping's side, exactly like such an error of the
camera's pose. Both are the same at every configuration near the one registered, so one frame
at a configuration the operator knows (the stage's home, read on its scales) measures them: the
rigid correction that brings the measured marker pose onto the kinematic one. Later frames are
corrected by it before the stage's inverse kinematics, so the bias no longer decides which way a
joint rounds to its step (the stage's Z step is 20 um)."""

import numpy as np


class CameraRegistration:
    """correction (4x4, camera frame): corrected camera_from_marker = correction @ measured."""

    def __init__(self, kin, correction, offset_mm=None):
        self.kin = kin
        self.correction = np.asarray(correction, dtype=float)
        self._offset_mm = None if offset_mm is None else np.asarray(offset_mm, dtype=float)

    @classmethod
    def at_known_configuration(cls, kin, joints, measured_camera_from_marker):
        """From one frame mapped at `joints`, where the stage is known to be. Raises ValueError for
        joints out of range or a pose that is not rigid."""
        known = kin.validate(joints)
        measured = np.asarray(measured_camera_from_marker, dtype=float)
        if measured.shape != (4, 4) or not np.all(np.isfinite(measured)):
            raise ValueError("the measured camera_from_marker must be a finite 4x4 matrix")
        r = measured[:3, :3]
        if not np.allclose(r.T @ r, np.eye(3), atol=1e-6) or abs(np.linalg.det(r) - 1) > 1e-6:
            raise ValueError("the measured camera_from_marker is not a rigid transform")
        kinematic = kin.camera_from_frame("marker", known)
        return cls(kin, kinematic @ np.linalg.inv(measured), kinematic[:3, 3] - measured[:3, 3])

    @property
    def offset_mm(self):
        """How far the correction moves the marker's origin at the registered pose (mm, camera
        frame: z along the line of sight). Not the correction's own translation, which also holds
        its small rotation's lever arm about the camera."""
        if self._offset_mm is not None:
            return self._offset_mm
        return self.correction[:3, 3]

    def joints(self, measured_camera_from_marker, seed):
        """The marker's joints for a measured pose, corrected; `seed` (the uncorrected joints, which
        also fix the joints that do not carry the marker) starts the inverse kinematics."""
        corrected = self.correction @ np.asarray(measured_camera_from_marker, dtype=float)
        target = self.kin.chamber_from_camera(seed) @ corrected
        solved, _ = self.kin.solve_inverse_kinematics("marker", target, self.kin.joints_moving("marker"), seed=seed)
        return solved
