"""Online adaptive-locomotion controller of thesis ch. 7 and its experiments in PyBullet."""
