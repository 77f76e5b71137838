from rtgrasp_robot.cli.main import entry

entry()
