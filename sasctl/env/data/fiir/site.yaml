# How the L3b prompts name the robot and describe the site (sasctl; not part of the dataset).
robot: SAIM Xplorer
description: an autonomous mobile robot navigating a corridor
segments: corridor segments
