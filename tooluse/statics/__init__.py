"""Statics of the held tool: the force problem (pads, part reactions, joint torques) as cone
programs and the closed forms of the thesis's models; pure numpy and Clarabel."""
