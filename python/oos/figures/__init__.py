"""Pictures (PNG, matplotlib): the client before and after a run (`client`) and the arm's
workspace model (`workspace`)."""
