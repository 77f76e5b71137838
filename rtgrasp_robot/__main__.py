from rtgrasp_robot.cli.main import main

raise SystemExit(main())
