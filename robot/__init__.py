"""The robot side of robocue: the ABB IRB 7600-500 on its linear track and its link."""
