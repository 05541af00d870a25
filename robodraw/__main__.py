from robodraw.cli import main

raise SystemExit(main())
