"""Running a mission: assembling it on connected devices (written once, used by the CLI, the
evaluation and the fault matrix), the tick loop, the mission record and launching the sim.
Imports skills, trees and devices; never the MuJoCo rig itself."""
