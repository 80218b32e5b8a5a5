"""The bottom layer: validated parameters, the compilation policy, component contracts."""
