"""omnisnake: simulator of the omnidirectional snake robot of Ye, Ma, Li and Wang (2004)."""
