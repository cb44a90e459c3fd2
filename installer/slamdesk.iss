; Inno Setup 6 script: turns the Windows bundle (installer\dist\SlamDesk) into SlamDesk-<version>-setup.exe.
; On Windows, with Inno Setup 6.3 or later installed:
;   python installer\build.py --setup        (bundle, then this script)
; or, after python installer\build.py:  iscc installer\slamdesk.iss
; Installs per user, without admin rights, into %LOCALAPPDATA%\Programs\SlamDesk.

; The version is written only in pyproject.toml; build.py copies it into build\version.iss.
#define VersionFile AddBackslash(SourcePath) + "build\version.iss"
#if FileExists(VersionFile)
  #include VersionFile
#else
  #error build\version.iss is missing: run "python installer\build.py" first (it writes it from pyproject.toml)
#endif
#ifndef BundleDir
  #define BundleDir "dist\SlamDesk"
#endif
#define AppName "SlamDesk"
#define AppExe "SlamDesk.exe"
#define CliExe "slamdesk-cli.exe"
#define SessionProgId "SlamDesk.Session"

[Setup]
; AppId identifies the installation for upgrades and the uninstaller: never change it.
AppId={{B466188F-A5F9-4C33-8680-ED7777DC9175}
AppName={#AppName}
AppVersion={#AppVersion}
AppVerName={#AppName} {#AppVersion}
AppPublisher=SlamDesk
DefaultDirName={autopf}\{#AppName}
DefaultGroupName={#AppName}
DisableProgramGroupPage=yes
PrivilegesRequired=lowest
ArchitecturesAllowed=x64compatible
ArchitecturesInstallIn64BitMode=x64compatible
OutputDir=dist
OutputBaseFilename={#AppName}-{#AppVersion}-setup
SetupIconFile=..\resources\icons\slamdesk.ico
UninstallDisplayIcon={app}\{#AppExe}
UninstallDisplayName={#AppName} {#AppVersion}
ChangesAssociations=yes
Compression=lzma2/max
SolidCompression=yes
WizardStyle=modern

[Languages]
Name: "english"; MessagesFile: "compiler:Default.isl"

[Tasks]
Name: "desktopicon"; Description: "{cm:CreateDesktopIcon}"; GroupDescription: "{cm:AdditionalIcons}"; Flags: unchecked
Name: "mcapassoc"; Description: "Open .mcap sessions with {#AppName}"; GroupDescription: "File associations:"

[Files]
Source: "{#BundleDir}\*"; DestDir: "{app}"; Flags: ignoreversion recursesubdirs createallsubdirs

[Icons]
Name: "{group}\{#AppName}"; Filename: "{app}\{#AppExe}"; Comment: "SLAM for an iRobot Create with a Kinect"
Name: "{group}\Uninstall {#AppName}"; Filename: "{uninstallexe}"
Name: "{autodesktop}\{#AppName}"; Filename: "{app}\{#AppExe}"; Tasks: desktopicon

[Registry]
; HKA is HKCU for a per-user install: Software\Classes there needs no admin rights.
Root: HKA; Subkey: "Software\Classes\.mcap\OpenWithProgids"; ValueType: string; ValueName: "{#SessionProgId}"; ValueData: ""; Flags: uninsdeletevalue; Tasks: mcapassoc
Root: HKA; Subkey: "Software\Classes\.mcap"; ValueType: string; ValueName: ""; ValueData: "{#SessionProgId}"; Flags: uninsdeletevalue; Tasks: mcapassoc
Root: HKA; Subkey: "Software\Classes\{#SessionProgId}"; ValueType: string; ValueName: ""; ValueData: "{#AppName} session"; Flags: uninsdeletekey; Tasks: mcapassoc
Root: HKA; Subkey: "Software\Classes\{#SessionProgId}\DefaultIcon"; ValueType: string; ValueName: ""; ValueData: "{app}\{#AppExe},0"; Tasks: mcapassoc
Root: HKA; Subkey: "Software\Classes\{#SessionProgId}\shell\open\command"; ValueType: string; ValueName: ""; ValueData: """{app}\{#AppExe}"" --session ""%1"""; Tasks: mcapassoc
Root: HKA; Subkey: "Software\Classes\Applications\{#AppExe}\SupportedTypes"; ValueType: string; ValueName: ".mcap"; ValueData: ""; Flags: uninsdeletekey; Tasks: mcapassoc

[Run]
Filename: "{app}\{#AppExe}"; Description: "{cm:LaunchProgram,{#AppName}}"; Flags: nowait postinstall skipifsilent
