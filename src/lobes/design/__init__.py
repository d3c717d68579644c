"""`lobes design`: search AMB controller gains for the deepest chatter-free cut."""
