"""The cell's robot model, shared by robot motion and the link: kinematics (Pinocchio), the
collision model (FCL) and the clearance anchor."""
